(* Table 11: arrays: any bounds, several dimensions, initial values with repeat counts.
   expect: a1 = 1; a3 = 0; a5 = 7; m = 6; neg = 3; len = 5 *)
PROGRAM P
VAR
  a : ARRAY[1..5] OF INT := [1, 2, 2(0), 7];
  g : ARRAY[0..1, 1..3] OF INT := [1, 2, 3, 4, 5, 6];
  n : ARRAY[-2..2] OF INT := [1, 2, 3, 4, 5];
  a1, a3, a5, m, neg, len, i : INT;
END_VAR
a1 := a[1]; a3 := a[3]; a5 := a[5]; m := g[1, 3]; neg := n[0];
FOR i := 1 TO 5 DO len := len + 1; END_FOR;
END_PROGRAM
