(* Table 22 (3rd edition): a nibble above 9 is no BCD digit: an error when it is converted.
   expect fault: is not BCD *)
PROGRAM P
VAR a : UINT; w : WORD := 16#4A; END_VAR
a := WORD_BCD_TO_UINT(w);
END_PROGRAM
