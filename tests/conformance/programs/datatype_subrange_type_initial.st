(* Table 11: a subrange TYPE with its own initial value, inside the range.
   expect: x = 50; y = 7 *)
TYPE PERCENT : INT (0..100) := 50; END_TYPE
PROGRAM P
VAR x : PERCENT; y : PERCENT := 7; END_VAR
END_PROGRAM
