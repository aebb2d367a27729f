(* Table 5: a typed literal's value must suit its type.
   expect error at 5:6: INT# needs an integer value *)
PROGRAM P
VAR x : INT; END_VAR
x := INT#1.5;
END_PROGRAM
