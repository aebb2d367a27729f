(* traffic_light_sfc.st - a pedestrian crossing as a Sequential Function Chart (IEC 61131-3 SFC).

   With the selector (Run) on, the cars have green; a press of the pedestrian button asks for the
   crossing, which comes once the cars have had 5 s of green: yellow 2 s, all red 1 s, walk 5 s
   (red for the cars), 2 s of clearance, then green again. A press during green or clearance is
   remembered (Listen), and the request is cleared when the walk light comes on (Granted, P1).
   With the selector off the chart leaves green for standby, where the yellow light flashes
   (0.5 s on, 0.5 s off) by two steps jumping to each other. Each lamp is a Boolean variable used
   as an action: it is on while a step that names it is active.

   Watch it live: Crossing.X, Crossing.T, Request (plclab exec --print, or the HMI). *)
PROGRAM TRAFFIC_LIGHT_SFC
VAR
    Run AT %IX0.0 : BOOL := TRUE;        (* selector switch *)
    WalkButton AT %IX0.1 : BOOL;         (* pedestrian button *)
    Red AT %QX0.0 : BOOL;
    Yellow AT %QX0.1 : BOOL;
    Green AT %QX0.2 : BOOL;
    Walk AT %QX0.3 : BOOL;               (* pedestrian light *)
    Request : BOOL;                      (* a pedestrian is waiting *)
END_VAR

(* standby: the yellow light flashes *)
INITIAL_STEP Dark: END_STEP
STEP Lit: Yellow(N); END_STEP

(* the cycle *)
STEP CarsGo: Green(N); Listen(N); END_STEP
STEP CarsSlow: Yellow(N); END_STEP
STEP AllRed: Red(N); END_STEP
STEP Crossing: Red(N); Walk(N); Granted(P1); END_STEP
STEP Clearing: Red(N); Listen(N); END_STEP

(* the selector decides first (priority 0); the flasher's jumps come after (priority 1) *)
TRANSITION FROM Dark TO CarsGo := Run; END_TRANSITION
TRANSITION FROM Lit TO CarsGo := Run; END_TRANSITION
TRANSITION (PRIORITY := 1) FROM Dark TO Lit := Dark.T >= T#500ms; END_TRANSITION
TRANSITION (PRIORITY := 1) FROM Lit TO Dark := Lit.T >= T#500ms; END_TRANSITION

TRANSITION FROM CarsGo TO Dark := NOT Run; END_TRANSITION
TRANSITION Asked (PRIORITY := 1) FROM CarsGo TO CarsSlow :
    Asked := Request AND CarsGo.T >= T#5s;
END_TRANSITION
TRANSITION FROM CarsSlow TO AllRed := CarsSlow.T >= T#2s; END_TRANSITION
TRANSITION FROM AllRed TO Crossing := AllRed.T >= T#1s; END_TRANSITION
TRANSITION FROM Crossing TO Clearing := Crossing.T >= T#5s; END_TRANSITION
TRANSITION FROM Clearing TO CarsGo := Clearing.T >= T#2s; END_TRANSITION

ACTION Listen:
    IF WalkButton THEN
        Request := TRUE;
    END_IF;
END_ACTION

ACTION Granted:
    Request := FALSE;
END_ACTION
END_PROGRAM
