(* Tables 5 and 10: real literals with exponents, typed REAL#, LREAL is binary64.
   expect: a = 1500.0; b = 0.01; c = 2.0; d = 0.1; e = -0.25 *)
PROGRAM P
VAR a, b, c : REAL; d, e : LREAL; END_VAR
a := 1.5E3; b := 1.0e-2; c := REAL#2; d := 0.1; e := -2.5E-1;
END_PROGRAM
