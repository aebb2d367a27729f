(* Tables 9 and 10: DATE, TIME_OF_DAY and DATE_AND_TIME literals, long and short prefixes.
   expect: d = D#2024-01-15; t = TOD#12:30:15.5; dt = DT#2024-01-15-12:30:00; d0 = D#1970-01-01 *)
PROGRAM P
VAR d, d0 : DATE; t : TOD; dt : DATE_AND_TIME; END_VAR
d := DATE#2024-01-15; t := TIME_OF_DAY#12:30:15.5; dt := DT#2024-01-15-12:30:00;
END_PROGRAM
