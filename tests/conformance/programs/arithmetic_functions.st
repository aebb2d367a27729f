(* Table 24: ADD, MUL (extensible), SUB, DIV, MOD, EXPT (and **, of a real base), MOVE; integer / truncates toward zero,
   MOD has the dividend's sign.
   expect: a = 10; b = 24; c = 7; d = -3; e = -1; f = 1; g = 3.5; h = 9.0; i = 42; j = 16.0 *)
PROGRAM P
VAR a, b, c, d, e, f, i : INT; g, h, j : REAL; END_VAR
a := ADD(1, 2, 3, 4); b := MUL(2, 3, 4); c := SUB(10, 3); d := DIV(-7, 2); e := MOD(-7, 3);
f := 7 MOD -3; g := DIV(7.0, 2.0); h := 3.0 ** 2; i := MOVE(42); j := EXPT(2.0, 4);
END_PROGRAM
