(* IEC 61131-3 and MatIEC refuse names with two underscores in a row; so does plclab (E101).
   expect error at 4:5: two underscores in a row *)
PROGRAM P
VAR __assert_1 : BOOL; END_VAR
END_PROGRAM
