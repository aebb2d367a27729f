(* CODESYS: the short-circuit AND_THEN and OR_ELSE are refused (IEC's AND and OR).
   expect error at 5:11: AND_THEN *)
PROGRAM P
VAR b : BOOL; END_VAR
b := TRUE AND_THEN FALSE;
END_PROGRAM
