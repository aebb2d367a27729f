(* CODESYS: an enumeration value written Type.VALUE beside IEC's Type#VALUE, also as a CASE label.
   expect: l = AMBER; n = 2 *)
TYPE Light : (RED, AMBER, GREEN); END_TYPE
PROGRAM P
VAR l : Light; n : INT; END_VAR
l := Light.AMBER;
CASE l OF Light.RED: n := 1; Light#AMBER: n := 2; END_CASE;
END_PROGRAM
