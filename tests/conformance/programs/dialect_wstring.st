(* IEC, CODESYS: WSTRING and its "double-quoted" literals, read as STRING.
   expect: w = 'abc'; n = 3 *)
PROGRAM P
VAR w : WSTRING; n : INT; END_VAR
w := "abc"; n := LEN(w);
END_PROGRAM
