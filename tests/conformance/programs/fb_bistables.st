(* Table 43: SR is set-dominant, RS reset-dominant; both hold their state.
   expect: sr_both = TRUE; rs_both = FALSE; held = TRUE *)
PROGRAM P
VAR s1 : SR; r1 : RS; h : SR; sr_both, rs_both, held : BOOL; n : INT; END_VAR
n := n + 1;
s1(S1 := TRUE, R := TRUE); sr_both := s1.Q1;
r1(S := TRUE, R1 := TRUE); rs_both := r1.Q1;
h(S1 := n = 1, R := FALSE); held := h.Q1;
END_PROGRAM
