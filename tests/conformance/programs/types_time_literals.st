(* Tables 8 and 10: durations T#, TIME#, with units d h m s ms us, fractions and a sign; LTIME.
   expect: a = T#1s500ms; b = T#1s500ms; c = T#2m; d = T#-250ms; e = T#1d2h3m4s5ms; f = T#0s; l = T#5us *)
PROGRAM P
VAR a, b, c, d, e, f : TIME; l : LTIME; END_VAR
a := T#1s500ms; b := T#1.5s; c := TIME#2m; d := T#-250ms; e := t#1d_2h_3m_4s_5ms; l := LTIME#5us;
END_PROGRAM
