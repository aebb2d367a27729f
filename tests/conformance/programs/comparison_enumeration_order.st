(* Enumeration values compare only with = and <>: GT of two is refused as > is.
   expect error at 6:6: cannot compare COLOR and COLOR *)
TYPE COLOR : (RED, GREEN, BLUE); END_TYPE
PROGRAM P
VAR b : BOOL; k : COLOR; END_VAR
b := GT(k, RED);
END_PROGRAM
