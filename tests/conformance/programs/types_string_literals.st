(* Tables 6 and 7: string literals, the $ escapes, STRING[n] truncated on store.
   expect: q = 'it's'; n = 2; l = 5; short = 'abc'; dollar = 1 *)
PROGRAM P
VAR q : STRING; n, l, dollar : INT; short : STRING[3]; END_VAR
q := 'it$'s'; n := LEN('$N$T'); short := 'abcdef'; l := LEN('a$$b$'c'); dollar := FIND('x$$', '$$') - 1;
END_PROGRAM
