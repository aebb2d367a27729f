(* Table 22 (3rd edition): the BCD conversions, each nibble one decimal digit.
   expect: a = 42; b = 16#42; c = 99; d = 16#12345678; e = 9999 *)
PROGRAM P
VAR a : UINT; b : WORD; c : USINT; d : DWORD; e : UINT; END_VAR
a := WORD_BCD_TO_UINT(16#42); b := UINT_TO_BCD_WORD(42); c := BYTE_BCD_TO_USINT(16#99);
d := UDINT_TO_BCD_DWORD(12345678); e := WORD_BCD_TO_UINT(UINT_TO_BCD_WORD(9999));
END_PROGRAM
