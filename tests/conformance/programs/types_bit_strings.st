(* Table 10: BYTE, WORD, DWORD, LWORD and a bit of a bit string (w.n).
   expect: b = 255; w = 65535; d = 4294967295; l = 18446744073709551615; bit3 = TRUE; bit4 = FALSE; w2 = 1 *)
PROGRAM P
VAR b : BYTE; w, w2 : WORD; d : DWORD; l : LWORD; bit3, bit4 : BOOL; END_VAR
b := BYTE#16#FF; w := WORD#16#FFFF; d := DWORD#16#FFFF_FFFF; l := LWORD#16#FFFF_FFFF_FFFF_FFFF;
w2 := 16#0008; bit3 := w2.3; bit4 := w2.4; w2.3 := FALSE; w2.0 := TRUE;
END_PROGRAM
