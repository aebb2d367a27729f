(* Table 45: CTUD counts up on CU, down on CD; R before LD before counting; QU, QD.
   expect after 8 scans: cv = 3; qu = TRUE; qd = FALSE; loaded = 7 *)
PROGRAM P
VAR c, l : CTUD; n, cv, loaded : INT; qu, qd : BOOL; END_VAR
n := n + 1;
c(CU := n MOD 2 = 1, CD := n = 4, R := FALSE, LD := FALSE, PV := 2); cv := c.CV; qu := c.QU; qd := c.QD;
l(CU := TRUE, CD := FALSE, R := FALSE, LD := TRUE, PV := 7); loaded := l.CV;
END_PROGRAM
