(* Table 11: a derived elementary type with its own initial value, TYPE MYINT : INT := 5.
   xfail: initial values of derived elementary and subrange types are not supported (E008)
   expect: a = 5 *)
TYPE MYINT : INT := 5; END_TYPE
PROGRAM P
VAR a : MYINT; END_VAR
END_PROGRAM
