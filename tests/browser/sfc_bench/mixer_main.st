(* The bench of the SFC view's browser test: the MIXER chart run as `mix`. STEPFLAGS is the type of
   the variables of the steps' names in mixer_flags_chart.xml, the chart for a compiler that does
   not run charts yet; the test forces their members X and T from the engineering screen. *)
TYPE STEPFLAGS : STRUCT X : BOOL; T : TIME; END_STRUCT; END_TYPE

CONFIGURATION bench
  RESOURCE plc ON PLC
    TASK main (INTERVAL := T#10ms);
    PROGRAM mix WITH main : MIXER;
  END_RESOURCE
END_CONFIGURATION
