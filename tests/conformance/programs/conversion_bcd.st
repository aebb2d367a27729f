(* Table 22 (3rd edition): the BCD conversions WORD_BCD_TO_UINT and UINT_TO_BCD_WORD.
   xfail: the BCD conversions are not implemented
   expect: a = 42; b = 16#42 *)
PROGRAM P
VAR a : UINT; b : WORD; END_VAR
a := WORD_BCD_TO_UINT(16#42); b := UINT_TO_BCD_WORD(42);
END_PROGRAM
