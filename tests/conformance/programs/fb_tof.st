(* Table 46: TOF: Q follows IN up at once and falls PT after IN falls.
   expect after 6 scans: q = FALSE; q3 = TRUE; et = T#30ms *)
PROGRAM P
VAR t : TOF; n : INT; q, q3 : BOOL; et : TIME; END_VAR
n := n + 1;
t(IN := n = 1, PT := T#30ms); q := t.Q; et := t.ET;
IF n = 3 THEN q3 := t.Q; END_IF;
END_PROGRAM
