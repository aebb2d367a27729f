(* Table 45: CTU counts rising edges of CU (an R_EDGE input), Q := CV >= PV, R clears CV.
   expect after 10 scans: cv = 5; q = TRUE; cleared = 0; first = 1 *)
PROGRAM P
VAR c, r, f : CTU; n, cv, cleared, first : INT; q : BOOL; END_VAR
n := n + 1;
c(CU := n MOD 2 = 1, R := FALSE, PV := 3); cv := c.CV; q := c.Q;
r(CU := TRUE, R := TRUE, PV := 1); cleared := r.CV;
f(CU := TRUE, PV := 1); IF n = 1 THEN first := f.CV; END_IF;
END_PROGRAM
