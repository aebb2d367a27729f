(* IEC 3rd edition, CODESYS, MatIEC: line comments (//) and block comments (/* to */) beside the classic ones.
   expect: x = 3 *)
PROGRAM P
VAR x : INT; END_VAR // a line comment
x := 1 /* a block comment */ + 2; (* the classic one *)
END_PROGRAM
