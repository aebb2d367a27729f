(* Table 22: BOOL and bit-string conversions.
   expect: a = 1; b = TRUE; c = FALSE; d = -1; e = 255; f = 16#00FF; g = 1 *)
PROGRAM P
VAR a, d : INT; b, c : BOOL; e : WORD; f : WORD; g : BYTE; END_VAR
a := BOOL_TO_INT(TRUE); b := INT_TO_BOOL(5); c := INT_TO_BOOL(0); d := WORD_TO_INT(16#FFFF);
e := BYTE_TO_WORD(16#FF); f := e; g := BOOL_TO_BYTE(TRUE);
END_PROGRAM
