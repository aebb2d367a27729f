(* Table 22: integer to integer conversions keep the low bits (two's complement).
   expect: a = 44; b = 4464; c = -1; d = 65535; e = 200; f = -56 *)
PROGRAM P
VAR a : SINT; b : INT; c : INT; d : UINT; e : USINT; f : SINT; END_VAR
a := INT_TO_SINT(300); b := DINT_TO_INT(70000); c := UINT_TO_INT(65535); d := INT_TO_UINT(-1);
e := INT_TO_USINT(200); f := USINT_TO_SINT(200);
END_PROGRAM
