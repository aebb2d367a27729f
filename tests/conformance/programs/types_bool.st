(* IEC 61131-3 table 10 (BOOL) and 5-7 (boolean literals): TRUE, FALSE, BOOL#1, BOOL#0.
   expect: a = TRUE; b = FALSE; c = TRUE; d = FALSE; e = FALSE *)
PROGRAM P
VAR a, b, c, d, e : BOOL; END_VAR
a := TRUE; b := FALSE; c := BOOL#1; d := BOOL#0;
END_PROGRAM
