(* CODESYS: the set and reset assignments S= and R= are refused (write IF ... THEN x := TRUE).
   expect error at 5:3: *)
PROGRAM P
VAR b : BOOL; END_VAR
b S= TRUE;
END_PROGRAM
