(* Table 71: operator precedence; unary minus binds tighter than **, operators group left to right.
   expect: a = 14; b = 20; c = 4.0; d = 2; e = FALSE; f = TRUE *)
PROGRAM P
VAR a, b, d : INT; c : REAL; e, f : BOOL; t : BOOL := TRUE; END_VAR
a := 2 + 3 * 4; b := (2 + 3) * 4; c := -2.0 ** 2; d := 8 / 2 / 2;
e := NOT t AND t; f := t OR t AND NOT t;
END_PROGRAM
