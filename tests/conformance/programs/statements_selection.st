(* Table 72: IF / ELSIF / ELSE and CASE with value lists, ranges and ELSE.
   expect: a = 2; b = 20; c = 99; d = 30 *)
PROGRAM P
VAR a, b, c, d, x : INT; END_VAR
x := 4;
IF x < 3 THEN a := 1; ELSIF x < 5 THEN a := 2; ELSE a := 3; END_IF;
CASE x OF 1, 2: b := 10; 3..5: b := 20; ELSE b := 0; END_CASE;
CASE x OF 1: c := 1; ELSE c := 99; END_CASE;
CASE x + 3 OF 7, 8: d := 30; END_CASE;
END_PROGRAM
