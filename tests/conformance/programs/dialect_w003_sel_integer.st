(* CODESYS, MatIEC: SEL with an integer selector; not 0 chooses IN1 (W003).
   expect warning W003 at 6:6
   expect: x = 2 *)
PROGRAM P
VAR x : INT; k : DINT := 5; END_VAR
x := SEL(k, 1, 2);
END_PROGRAM
