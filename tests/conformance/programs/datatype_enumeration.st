(* Table 11: enumerations: the first value is the default, a TYPE's own default, values by name,
   typed T#V, in CASE labels.
   expect: a = RED; b = GREEN; c = BLUE; d = 2; e = TRUE *)
TYPE
  COLOR : (RED, GREEN, BLUE);
  LIGHT : (OFF, DIM, BRIGHT) := DIM;
END_TYPE
PROGRAM P
VAR a : COLOR; b : COLOR := COLOR#GREEN; c : COLOR; l : LIGHT; d : INT; e : BOOL; END_VAR
c := BLUE;
CASE c OF RED: d := 1; BLUE: d := 2; END_CASE;
e := l = DIM;
END_PROGRAM
