(* Table 11: a subrange TYPE's initial value must lie in the range.
   expect error at 3:32: 0..100 *)
TYPE PERCENT : INT (0..100) := 150; END_TYPE
PROGRAM P
VAR x : PERCENT; END_VAR
END_PROGRAM
