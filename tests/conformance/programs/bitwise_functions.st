(* Table 26: AND, OR, XOR (extensible), NOT on bit strings and BOOL, as functions and operators.
   expect: a = 16#0F; b = 16#FF; c = 16#F0; d = 16#FF0F; e = TRUE; f = FALSE; g = 16#01 *)
PROGRAM P
VAR a, b, c, g : BYTE; d : WORD; e, f : BOOL; END_VAR
a := AND(BYTE#16#FF, BYTE#16#0F); b := OR(BYTE#16#F0, BYTE#16#0F); c := XOR(BYTE#16#FF, BYTE#16#0F);
d := NOT WORD#16#00F0; e := AND(TRUE, TRUE, NOT FALSE); f := XOR(TRUE, TRUE); g := BYTE#16#03 & BYTE#16#05;
END_PROGRAM
