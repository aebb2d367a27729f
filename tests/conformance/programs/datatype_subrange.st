(* Table 11: a subrange's default is its lower bound; its values stay inside it.
   expect: x = 50; y = 5; z = 10 *)
TYPE PERCENT : INT (0..100); END_TYPE
PROGRAM P
VAR x : PERCENT := 50; y : INT (5..10); z : INT (5..10); END_VAR
z := y + 5;
END_PROGRAM
