(* CODESYS, MatIEC: a BOOL stored in an integer is 1 or 0 (W002).
   expect warning W002 at 6:6
   expect: x = 1 *)
PROGRAM P
VAR x : INT; b : BOOL := TRUE; END_VAR
x := b;
END_PROGRAM
