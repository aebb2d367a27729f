(* Names that are Python keywords or builtins work as any other name.
   expect: class = 2; None = 3; self = 4; print = 5 *)
PROGRAM P
VAR class, None, self, print : INT; END_VAR
class := 2; None := class + 1; self := None + 1; print := self + 1;
END_PROGRAM
