(* Table 22: conversions to and from STRING.
   expect: a = '-42'; b = 123; c = 'TRUE'; d = 'T#1s500ms'; e = 1.5; f = 'FALSE' *)
PROGRAM P
VAR a, c, d, f : STRING; b : INT; e : REAL; END_VAR
a := INT_TO_STRING(-42); b := STRING_TO_INT('123'); c := BOOL_TO_STRING(TRUE); d := TIME_TO_STRING(T#1.5s);
e := STRING_TO_REAL('1.5'); f := BOOL_TO_STRING(FALSE);
END_PROGRAM
