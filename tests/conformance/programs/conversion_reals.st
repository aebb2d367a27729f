(* Table 22: REAL to integer rounds to nearest, ties to even (IEC 60559); TRUNC truncates.
   expect: a = 2; b = 4; c = -2; d = 3; e = -2; f = 2; g = 1.5; h = 3.0 *)
PROGRAM P
VAR a, b, c, d : INT; e, f : DINT; g : REAL; h : LREAL; END_VAR
a := REAL_TO_INT(2.5); b := REAL_TO_INT(3.5); c := REAL_TO_INT(-2.5); d := LREAL_TO_INT(2.6);
e := TRUNC(-2.7); f := REAL_TRUNC_DINT(2.9); g := LREAL_TO_REAL(1.5); h := INT_TO_LREAL(3);
END_PROGRAM
