(* Table 5: integer literals, based (2#, 8#, 16#), with underscores, typed (INT#, DINT#16#).
   expect: a = 255; b = 15; c = 10; d = 1000000; e = -5; f = 65535; g = 170 *)
PROGRAM P
VAR a, b, c, e : INT; d : DINT; f : DINT; g : INT; END_VAR
a := 16#FF; b := 8#17; c := 2#1010; d := 1_000_000; e := INT#-5; f := DINT#16#FFFF; g := 2#1010_1010;
END_PROGRAM
