(* Table 28: GT, GE, EQ, LE, LT (extensible: GT(a, b, c) is a > b AND b > c), NE.
   expect: a = TRUE; b = FALSE; c = TRUE; d = TRUE; e = TRUE; f = FALSE; g = TRUE; h = TRUE; i = TRUE *)
TYPE COLOR : (RED, GREEN, BLUE); END_TYPE
PROGRAM P
VAR a, b, c, d, e, f, g, h, i : BOOL; k : COLOR := GREEN; END_VAR
a := GT(3, 2, 1); b := GT(3, 2, 2); c := GE(3, 3, 1); d := EQ(2, 2, 2); e := LE(1, 1, 2); f := LT(1, 1);
g := NE(k, RED); h := LT('abc', 'abd'); i := EQ(k, GREEN) AND k <> BLUE;
END_PROGRAM
