(* Table 44: F_TRIG gives one pulse per falling edge; a CLK FALSE from the first call on is none
   (M starts TRUE).
   expect after 6 scans: edges = 2; never = 0 *)
PROGRAM P
VAR f, low : F_TRIG; n, edges, never : INT; END_VAR
n := n + 1;
f(CLK := n = 2 OR n = 3 OR n = 5);
IF f.Q THEN edges := edges + 1; END_IF;
low(CLK := FALSE);
IF low.Q THEN never := never + 1; END_IF;
END_PROGRAM
