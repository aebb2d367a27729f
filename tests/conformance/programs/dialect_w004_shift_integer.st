(* CODESYS, MatIEC: SHL/SHR/ROL/ROR of an integer, on its two's complement bits (W004).
   expect warning W004 at 6:6
   expect: x = 4; y = -2 *)
PROGRAM P
VAR x : INT := 1; y : INT := -4; END_VAR
x := SHL(x, 2);
y := SHR(y, 1);
END_PROGRAM
