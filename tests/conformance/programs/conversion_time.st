(* Table 22: TIME to and from integers counts milliseconds.
   expect: a = 1000; b = T#1s500ms; c = 90000 *)
PROGRAM P
VAR a, c : DINT; b : TIME; END_VAR
a := TIME_TO_DINT(T#1s); b := DINT_TO_TIME(1500); c := TIME_TO_DINT(T#1m30s);
END_PROGRAM
