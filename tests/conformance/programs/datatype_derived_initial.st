(* Table 11: a derived elementary type with its own initial value, TYPE MYINT : INT := 5.
   xfail: an initial value of a derived elementary type is refused (E008; subranges, enumerations and structures take one)
   expect: a = 5 *)
TYPE MYINT : INT := 5; END_TYPE
PROGRAM P
VAR a : MYINT; END_VAR
END_PROGRAM
