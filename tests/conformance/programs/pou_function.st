(* 2.5.1: a FUNCTION's result is assigned to its name; inputs formal or positional; VAR_OUTPUT.
   expect: a = 7; b = 7; lo = 3; hi = 4 *)
FUNCTION ADD3 : INT
VAR_INPUT x, y : INT; END_VAR
ADD3 := x + y;
END_FUNCTION
FUNCTION SPLIT : BOOL
VAR_INPUT v : INT; END_VAR
VAR_OUTPUT lo, hi : INT; END_VAR
lo := v / 2; hi := v - lo; SPLIT := TRUE;
END_FUNCTION
PROGRAM P
VAR a, b, lo, hi : INT; ok : BOOL; END_VAR
a := ADD3(3, 4); b := ADD3(y := 4, x := 3); ok := SPLIT(v := 7, lo => lo, hi => hi);
END_PROGRAM
