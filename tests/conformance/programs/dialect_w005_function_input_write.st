(* CODESYS, MatIEC: a FUNCTION writing its own VAR_INPUT (its copy) (W005).
   expect warning W005 at 6:1
   expect: x = 6; a = 3 *)
FUNCTION TWICE : INT
VAR_INPUT v : INT; END_VAR
v := v * 2; TWICE := v;
END_FUNCTION
PROGRAM P
VAR x : INT; a : INT := 3; END_VAR
x := TWICE(a);
END_PROGRAM
