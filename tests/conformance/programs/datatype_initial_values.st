(* Table 12 (2nd ed. 2.4.2): variables start at their type's initial value unless given one;
   VAR_TEMP starts again every call.
   expect after 3 scans: i = 0; b = FALSE; r = 0.0; s = ''; t = T#0s; d = D#1970-01-01; k = 5; temp = 1 *)
PROGRAM P
VAR i : INT; b : BOOL; r : REAL; s : STRING; t : TIME; d : DATE; k : INT := 5; temp : INT; END_VAR
VAR_TEMP tt : INT; END_VAR
tt := tt + 1; temp := tt;
END_PROGRAM
