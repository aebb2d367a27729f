(* Table 11 (3rd edition): enumerations with given values; the next unvalued one counts on;
   TO_INT gives the value (as CODESYS does).
   expect: k = 6; m = 5; high = TRUE *)
TYPE LEVEL : (LOW := 1, MID := 5, HIGH) ; END_TYPE
PROGRAM P
VAR lv : LEVEL := HIGH; k, m : INT; mid : LEVEL := MID; high : BOOL; END_VAR
k := TO_INT(lv); m := TO_INT(mid); high := lv = LEVEL#HIGH;
END_PROGRAM
