(* Table 11: an index outside the bounds is an error (checked at run time).
   expect fault: index *)
PROGRAM P
VAR a : ARRAY[1..3] OF INT; k : INT := 4; x : INT; END_VAR
x := a[k];
END_PROGRAM
