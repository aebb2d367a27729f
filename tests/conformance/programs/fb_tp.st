(* Table 46: TP: a rising IN starts a pulse of PT that IN does not shorten or retrigger.
   expect after 6 scans: q = FALSE; q2 = TRUE; q3 = TRUE; et = T#0s *)
PROGRAM P
VAR t : TP; n : INT; q, q2, q3 : BOOL; et : TIME; END_VAR
n := n + 1;
t(IN := n = 1 OR n = 3, PT := T#30ms); q := t.Q; et := t.ET;
IF n = 2 THEN q2 := t.Q; END_IF;
IF n = 3 THEN q3 := t.Q; END_IF;
END_PROGRAM
