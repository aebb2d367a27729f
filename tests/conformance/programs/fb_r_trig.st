(* Table 44: R_TRIG gives one pulse per rising edge; a CLK TRUE on the first call is an edge.
   expect after 6 scans: edges = 2; first = TRUE *)
PROGRAM P
VAR r, f0 : R_TRIG; n, edges : INT; clk, first : BOOL; END_VAR
n := n + 1;
clk := n = 2 OR n = 3 OR n = 5;
r(CLK := clk);
IF r.Q THEN edges := edges + 1; END_IF;
f0(CLK := TRUE);
IF n = 1 THEN first := f0.Q; END_IF;
END_PROGRAM
