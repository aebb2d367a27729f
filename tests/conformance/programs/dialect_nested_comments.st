(* CODESYS: comments nested inside comments; IEC 61131-3 does not nest them, nor does plclab.
   expect error at 5:28: expected *)
PROGRAM P
VAR x : INT; END_VAR
(* outer (* inner *) still outer *) x := 1;
END_PROGRAM
