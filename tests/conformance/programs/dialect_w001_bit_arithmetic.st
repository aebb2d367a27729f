(* CODESYS, MatIEC: arithmetic on a bit string, as on the unsigned integer of its size (W001).
   expect warning W001 at 6:8
   expect: w = 0; b = 255 *)
PROGRAM P
VAR w : WORD := 16#FFFF; b : BYTE; END_VAR
w := w + 1;
b := b - 1;
END_PROGRAM
