(* Table 10: REAL is IEC 60559 binary32, rounded on every store.
   expect: r = 0.10000000149011612; lr = 0.10000000149011612; big = 16777216.0 *)
PROGRAM P
VAR r : REAL; lr : LREAL; big : REAL; END_VAR
r := 0.1; lr := REAL_TO_LREAL(r); big := 16777216.0; big := big + 1.0;
END_PROGRAM
