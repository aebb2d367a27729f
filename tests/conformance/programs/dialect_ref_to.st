(* IEC 3rd edition, CODESYS: REF_TO references are refused.
   expect error at 4:16: expected *)
PROGRAM P
VAR p : REF_TO INT; END_VAR
END_PROGRAM
