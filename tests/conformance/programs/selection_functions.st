(* Table 27: SEL, MAX, MIN (extensible), LIMIT, MUX.
   expect: a = 1; b = 2; c = 5; d = -3; e = 100; f = 0; g = 20; h = T#2s; i = 'b' *)
PROGRAM P
VAR a, b, c, d, e, f, g : INT; h : TIME; i : STRING; END_VAR
a := SEL(FALSE, 1, 2); b := SEL(G := TRUE, IN0 := 1, IN1 := 2); c := MAX(1, 5, 3); d := MIN(4, -3, 0);
e := LIMIT(0, 150, 100); f := LIMIT(MN := 0, IN := -5, MX := 100); g := MUX(1, 10, 20, 30);
h := MAX(T#1s, T#2s); i := MAX('a', 'b');
END_PROGRAM
