(* CODESYS, MatIEC: dates and times of day to and from integers, in CODESYS's units (DATE and DT
   in seconds since 1970-01-01, TOD in milliseconds since midnight).
   expect: s = 86400; d = DT#1970-01-02-00:00:00; ms = 45000000; tod = TOD#12:30:00 *)
PROGRAM P
VAR s : LINT; d : DT; ms : DINT; tod : TOD; END_VAR
s := DT_TO_LINT(DT#1970-01-02-00:00:00); d := UDINT_TO_DT(86400); ms := TOD_TO_DINT(TOD#12:30:00);
tod := DINT_TO_TOD(45000000);
END_PROGRAM
