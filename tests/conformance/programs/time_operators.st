(* Table 30: +, -, *, / and comparisons on TIME, TOD, DT as operators.
   expect: a = T#1s500ms; b = T#-500ms; c = T#2s; d = TRUE; e = TOD#01:00:00; f = T#250ms *)
PROGRAM P
VAR a, b, c, f : TIME; d : BOOL; e : TOD; END_VAR
a := T#1s + T#500ms; b := T#500ms - T#1s; c := T#1s * 2; d := T#1s > T#999ms;
e := TOD#00:30:00 + T#30m; f := T#1s / 4;
END_PROGRAM
