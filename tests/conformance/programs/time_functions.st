(* Table 30: the functions of time data types.
   expect: a = T#1s500ms; b = T#500ms; c = T#3s; d = T#500ms; e = TOD#00:30:00; f = T#1d;
           g = T#1h; h = DT#2024-01-15-12:30:00; i = D#2024-01-15; j = TOD#12:30:00 *)
PROGRAM P
VAR a, b, c, d, f, g : TIME; e, j : TOD; h : DT; i : DATE; END_VAR
a := ADD_TIME(T#1s, T#500ms); b := SUB_TIME(T#1s, T#500ms); c := MUL_TIME(T#1s500ms, 2);
d := DIV_TIME(T#1s, 2); e := ADD_TOD_TIME(TOD#23:30:00, T#1h); f := SUB_DATE_DATE(D#2024-01-02, D#2024-01-01);
g := SUB_DT_DT(DT#2024-01-15-13:30:00, DT#2024-01-15-12:30:00);
h := CONCAT_DATE_TOD(D#2024-01-15, TOD#12:30:00); i := DT_TO_DATE(h); j := DT_TO_TOD(h);
END_PROGRAM
