(* IEC 3rd edition, CODESYS: a structure TYPE's own initial value after END_STRUCT.
   expect: a = 1; b = 2 *)
TYPE S : STRUCT a : INT; b : INT := 2; END_STRUCT := (a := 1); END_TYPE
PROGRAM P
VAR s1 : S; a, b : INT; END_VAR
a := s1.a; b := s1.b;
END_PROGRAM
