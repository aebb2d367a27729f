(* Table 25: SHL, SHR, ROL, ROR on bit strings.
   expect: a = 16#02; b = 1; c = 16#03; d = 16#C0; e = 16#F000; f = 16#0F *)
PROGRAM P
VAR a, c, d, f : BYTE; b, e : WORD; END_VAR
a := SHL(BYTE#16#81, 1); b := SHR(WORD#16#8000, 15); c := ROL(BYTE#16#81, 1); d := ROR(BYTE#16#81, 1);
e := SHL(IN := WORD#16#0F0F, N := 12); f := SHR(BYTE#16#F0, 4);
END_PROGRAM
