(* Table 23: ABS, SQRT, LN, LOG, EXP, SIN, COS, TAN, ASIN, ACOS, ATAN, EXPT.
   expect: a = 5; b = 4.0; c = 0.0; d = 2.0; e = 1.0; f = 0.0; g = 1.0; h = 0.0; i = 1.5707963705062866;
           j = 0.0; k = 0.0; m = 8.0; n = 2.5 *)
PROGRAM P
VAR a : INT; b, c, d, e, f, g, h, i, j, k, m, n : REAL; END_VAR
a := ABS(-5); b := SQRT(16.0); c := LN(1.0); d := LOG(100.0); e := EXP(0.0); f := SIN(0.0);
g := COS(0.0); h := TAN(0.0); i := ASIN(1.0); j := ACOS(1.0); k := ATAN(0.0); m := EXPT(2.0, 3);
n := ABS(-2.5);
END_PROGRAM
