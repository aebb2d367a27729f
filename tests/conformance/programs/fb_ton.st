(* Table 46: TON: Q rises once IN has been TRUE for PT; ET counts up to PT.
   expect after 6 scans: q = TRUE; et = T#50ms; q4 = FALSE; et4 = T#30ms *)
PROGRAM P
VAR t : TON; n : INT; q, q4 : BOOL; et, et4 : TIME; END_VAR
n := n + 1;
t(IN := TRUE, PT := T#50ms); q := t.Q; et := t.ET;
IF n = 4 THEN q4 := t.Q; et4 := t.ET; END_IF;
END_PROGRAM
