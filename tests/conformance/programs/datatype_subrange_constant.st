(* Table 11: a constant outside the subrange is refused.
   expect error at 5:6: 0..100 *)
PROGRAM P
VAR x : INT (0..100); END_VAR
x := 101;
END_PROGRAM
