(* CODESYS: {pragmas} are read and ignored (but {attribute 'symbol'}, docs/tag-server.md).
   expect: x = 1 *)
PROGRAM P
{attribute 'qualified_only'}
VAR x : INT; END_VAR
{warning 'a pragma'}
x := 1;
END_PROGRAM
