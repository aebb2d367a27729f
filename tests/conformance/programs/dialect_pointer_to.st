(* CODESYS: POINTER TO is refused, at the first word plclab does not know.
   expect error at 4:17: expected *)
PROGRAM P
VAR p : POINTER TO INT; END_VAR
END_PROGRAM
