(* Table 22 (3rd edition): the generic TO_<type> conversion of any elementary input.
   expect: a = 7; b = 2.0; c = 'TRUE' *)
PROGRAM P
VAR a : INT; b : REAL; c : STRING; s : SINT := 7; END_VAR
a := TO_INT(s); b := TO_REAL(2); c := TO_STRING(TRUE);
END_PROGRAM
