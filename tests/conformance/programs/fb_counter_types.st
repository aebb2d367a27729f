(* Table 45: the typed counters (CTU_DINT, ...), PV and CV of their type.
   expect after 3 scans: cv = 2; q = FALSE *)
PROGRAM P
VAR c : CTU_DINT; n : INT; cv : DINT; q : BOOL; END_VAR
n := n + 1;
c(CU := n <> 2, PV := DINT#100000); cv := c.CV; q := c.Q;
END_PROGRAM
