(* Table 72: FOR (the end and step evaluated once; negative steps), WHILE, REPEAT, EXIT, CONTINUE.
   expect: s = 15; i = 6; down = 3; w = 4; rep = 3; ex = 3; odd = 25 *)
PROGRAM P
VAR s, i, down, w, rep, ex, odd, k : INT; END_VAR
FOR i := 1 TO 5 DO s := s + i; END_FOR;
FOR k := 9 TO 1 BY -3 DO down := down + 1; END_FOR;
WHILE w < 4 DO w := w + 1; END_WHILE;
REPEAT rep := rep + 1; UNTIL rep >= 3 END_REPEAT;
FOR k := 1 TO 10 DO IF k > 3 THEN EXIT; END_IF; ex := k; END_FOR;
FOR k := 1 TO 10 DO IF k MOD 2 = 0 THEN CONTINUE; END_IF; odd := odd + k; END_FOR;
END_PROGRAM
