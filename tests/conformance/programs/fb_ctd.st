(* Table 45: CTD loads PV with LD, counts CD edges down (past 0, to the type's minimum), Q := CV <= 0.
   expect after 6 scans: cv = -1; q = TRUE *)
PROGRAM P
VAR c : CTD; n, cv : INT; q : BOOL; END_VAR
n := n + 1;
c(CD := n MOD 2 = 0, LD := n = 1, PV := 2); cv := c.CV; q := c.Q;
END_PROGRAM
