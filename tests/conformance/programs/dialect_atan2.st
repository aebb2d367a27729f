(* Some dialects: ATAN2(Y, X), the angle of the point (X, Y).
   expect: a = 0.7853981852531433; b = 3.1415927410125732 *)
PROGRAM P
VAR a, b : REAL; END_VAR
a := ATAN2(1.0, 1.0); b := ATAN2(Y := 0.0, X := -1.0);
END_PROGRAM
