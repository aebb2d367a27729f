(* Integer division by zero is a run-time fault (IEC: an error).
   expect fault: integer division by zero *)
PROGRAM P
VAR x : INT; zero : INT; END_VAR
x := 1 / zero;
END_PROGRAM
