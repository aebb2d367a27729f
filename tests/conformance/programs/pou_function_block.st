(* 2.5.2: FUNCTION_BLOCK instances keep their state; inputs not given keep their value; outputs
   are read after the call.
   expect after 3 scans: total = 9; last = 3 *)
FUNCTION_BLOCK ACC
VAR_INPUT step : INT := 1; END_VAR
VAR_OUTPUT total : INT; END_VAR
total := total + step;
END_FUNCTION_BLOCK
PROGRAM P
VAR acc : ACC; n, total, last : INT; END_VAR
n := n + 1;
IF n = 1 THEN acc(step := 3); ELSE acc(); END_IF;
total := acc.total; last := acc.step;
END_PROGRAM
