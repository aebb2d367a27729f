(* Table 5: an untyped literal takes the type it is stored in, and must fit it.
   expect error at 5:6: does not fit in INT *)
PROGRAM P
VAR x : INT; END_VAR
x := 70000;
END_PROGRAM
