(* CODESYS: STRING(n) for STRING[n].
   expect: s = 'ab'; l = 2 *)
PROGRAM P
VAR s : STRING(2); l : INT; END_VAR
s := 'abc'; l := LEN(s);
END_PROGRAM
