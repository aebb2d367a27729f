(* Table 29: LEN, LEFT, RIGHT, MID, CONCAT (extensible), INSERT, DELETE, REPLACE, FIND.
   expect: a = 5; b = 'he'; c = 'llo'; d = 'el'; e = 'abcdef'; f = 'abXYc'; g = 'aef'; h = 'aXYef'; i = 3; j = 0 *)
PROGRAM P
VAR a, i, j : INT; b, c, d, e, f, g, h : STRING; END_VAR
a := LEN('hello'); b := LEFT('hello', 2); c := RIGHT('hello', 3); d := MID('hello', 2, 2);
e := CONCAT('ab', 'cd', 'ef'); f := INSERT('abc', 'XY', 2); g := DELETE('abcdef', 3, 2);
h := REPLACE('abcdef', 'XY', 3, 2); i := FIND('abcdef', 'cd'); j := FIND('abc', 'x');
END_PROGRAM
