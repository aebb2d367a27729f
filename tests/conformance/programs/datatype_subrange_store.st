(* Table 11: a store outside the subrange is an error at run time.
   expect fault: subrange *)
PROGRAM P
VAR x : INT (0..100); k : INT := 101; END_VAR
x := k;
END_PROGRAM
