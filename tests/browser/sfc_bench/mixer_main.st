(* The bench of the SFC view's browser test: the MIXER chart of mixer_chart.xml run as `mix`. *)
CONFIGURATION bench
  RESOURCE plc ON PLC
    TASK main (INTERVAL := T#10ms);
    PROGRAM mix WITH main : MIXER;
  END_RESOURCE
END_CONFIGURATION
