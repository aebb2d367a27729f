(* The bench of the SFC view's browser test: the MIXER chart (mixer_chart.xml) run as `mix`. Until
   the engine runs charts, each step's X and T are the members of a variable of the step's name
   (STEPFLAGS), which the test forces from the engineering screen. *)
TYPE STEPFLAGS : STRUCT X : BOOL; T : TIME; END_STRUCT; END_TYPE

CONFIGURATION bench
  RESOURCE plc ON PLC
    TASK main (INTERVAL := T#10ms);
    PROGRAM mix WITH main : MIXER;
  END_RESOURCE
END_CONFIGURATION
