(* Table 11: structures: field initial values, nesting, a TYPE's own initial value, value copies.
   expect: x = 3; y = 1.5; inner = 9; copied = 3; over = 7 *)
TYPE
  PT : STRUCT x : INT := 3; y : REAL := 1.5; END_STRUCT;
  BOX : STRUCT corner : PT; tag : INT := 9; END_STRUCT;
  PT7 : PT := (x := 7);
END_TYPE
PROGRAM P
VAR p, q : PT; b : BOX; s : PT7; x, inner, copied, over : INT; y : REAL; END_VAR
x := p.x; y := p.y; inner := b.tag;
q := p; p.x := 100; copied := q.x; over := s.x;
END_PROGRAM
