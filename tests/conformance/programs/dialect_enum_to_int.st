(* CODESYS: TO_INT of an enumeration value gives its value.
   expect: x = 5 *)
TYPE MODE : (IDLE, RUN := 5); END_TYPE
PROGRAM P
VAR x : INT; m : MODE := RUN; END_VAR
x := TO_INT(m);
END_PROGRAM
