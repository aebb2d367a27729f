(* silva2013.st - state feedback for the cart-pendulum of Silva (UNESP 2013), sec. 5.1, 5.2, App. C.

   What one scan does (task CONTROL, every 10 ms):
     1. operator commands: Start / Stop set and clear bob1, the run permission of Appendix C
     2. scaling: pot counts -> cart position x (m) and rod angle theta (rad)
     3. the states the PLC cannot measure: x' from the derivative filter 20 s/(s + 20),
        beta = integral of theta
     4. the set-point: HOLD, STEP or SINE, chosen by the operator
     5. the control law u = -K X - KI * xi, clamped to -10..+10 V, sent as mV counts
     6. the travel limits of Appendix C, printed as in the seed (they override the motor)

   States of the seed's model (sec. 5.1): X = [x - Setpoint, beta, x', theta] (beta' = theta).
   Gains: pole placement at -2, -20, -10, -6 on the seed's A, B gives K = [-157, -3833, 39, -699]
   (the seed's rounded values; scipy's place_poles gives [-157.69, -3832.90, 39.23, -699.10],
   39.34 for the third with the -16.9 printed in sec. 5.1).
   Units: x in m, beta in rad s, x' in m/s, theta in rad, u in V.
   Signs (checked on the plant): positive theta leans the rod toward +x, positive volts push the
   cart toward +x. The position gain is negative: to bring the cart back from +x the law first
   pushes it further toward +x so that the rod leans back (the pendulum is non-minimum phase).

   The integrator of the cart position error (sec. 5.2) is the fifth state xi = integral of
   (x - RefModel), with KI = -50 V/(m s), the same sign as the position gain. RefModel is the
   set-point through a lag of 0.5 s (the slowest designed pole, -2 rad/s), so the integrator does
   not wind up while the state feedback is still carrying the cart to a new set-point: it corrects
   only what the state feedback alone leaves (the integration constant of beta, the motor dead
   zone). The design, the stability check and the measured results: docs/silva2013-controller.md.

   Seed names kept: IN_Carro_Analogical, IN_Haste_Analogica (pot counts), motor (command),
   bob1, Retardo1, pre1, bob2, efe1 (Appendix C). *)

TYPE
    SETPOINT_MODE : (SP_HOLD, SP_STEP, SP_SINE);
    STOP_CAUSE : (STOP_NONE, STOP_OPERATOR, STOP_CART_LIMIT, STOP_ROD_LIMIT, STOP_SCAN_GAP, STOP_COMM_LOSS);
END_TYPE

PROGRAM SILVA2013
VAR
    (* ---- field I/O (the silva2013 rig's I/O module, docs/plant-io.md) ---- *)
    IN_Carro_Analogical AT %IW0 : INT;   (* AI0 cart pot, counts: 5850 at x = 0, 210 per cm *)
    IN_Haste_Analogica AT %IW1 : INT;    (* AI1 rod pot, counts: 4750 upright, 10000 per 340 deg *)
    motor AT %QW0 : INT;                 (* AO0 motor command, mV: -10000..10000 for -10..+10 V *)
    DriveEnable AT %QX0.0 : BOOL;        (* drive enable, wired to the drive's coil C0 *)

    (* ---- operator tags (HMI) ---- *)
    Start : BOOL;                        (* rising edge: start, and re-arm after a limit trip *)
    Stop : BOOL;                         (* TRUE: stop, clears bob1 (wins over Start) *)
    AutoStart : BOOL := TRUE;            (* start by itself once after power-up (see 1. below) *)
    SetpointMode : SETPOINT_MODE := SP_HOLD;
    SetpointBase : REAL := 0.0;          (* m: position held in HOLD, centre of STEP and SINE *)
    SetpointAmplitude : REAL := 0.05;    (* m: size of the step, amplitude of the sine *)
    SetpointPeriod : REAL := 10.0;       (* s: period of the sine *)
    Setpoint : REAL;                     (* m: the cart set-point in use (read only) *)
    Running : BOOL;                      (* read only: the loop is closed (= bob1) *)
    StopCause : STOP_CAUSE;              (* read only: why the loop last opened *)

    (* ---- gains (sec. 5.1 pole placement, plus the position integrator) ---- *)
    K1 : REAL := -157.0;                 (* V/m       on x - Setpoint *)
    K2 : REAL := -3833.0;                (* V/(rad s) on beta *)
    K3 : REAL := 39.0;                   (* V s/m     on x' *)
    K4 : REAL := -699.0;                 (* V/rad     on theta = beta' *)
    KI : REAL := -50.0;                  (* V/(m s)   on xi, the integral of the position error *)

    (* ---- measured and estimated states ---- *)
    x : REAL;                            (* m, cart position from the rail centre *)
    theta : REAL;                        (* rad, rod angle from upright, positive leans toward +x *)
    x_dot : REAL;                        (* m/s, from the derivative filter *)
    beta : REAL;                         (* rad s, integral of theta *)
    xi : REAL;                           (* m s, integral of x - RefModel.XOUT *)
    u : REAL;                            (* V, control voltage after the clamp *)
    Saturated : BOOL;                    (* the clamp was active on the last scan *)

    (* ---- blocks ---- *)
    Derivador : DERIV_FILTER;            (* the seed's 20 s/(s + 20) = s/(0.05 s + 1) *)
    BetaIntegral : INTEGRAL;             (* beta = integral of theta *)
    PositionIntegral : INTEGRAL;         (* xi = integral of the position error *)
    RefModel : LAG;                      (* set-point as the state feedback follows it *)
    SineTime : INTEGRAL;                 (* s since SINE was selected *)
    SineOn : BOOL;                       (* the sine set-point is running *)
    StartEdge : R_TRIG;
    PowerUp : TON;                       (* time since power-up, up to AUTO_START_WINDOW *)
    RodUp : BOOL;                        (* the rod is within START_COUNTS of upright *)
    AutoGo : BOOL;                       (* this scan is the automatic start *)
    Starting : BOOL;                     (* the first scan of a run *)
    WasRunning : BOOL;                   (* bob1 before Appendix C, this scan *)
    AutoDone : BOOL;                     (* the automatic start has been used *)
    ScanGap : TON;                       (* time since the previous scan *)
    Paused : BOOL;                       (* the previous scan was more than MAX_SCAN_GAP ago *)

    (* ---- Appendix C travel limits ---- *)
    bob1 : BOOL;                         (* run permission: set by Start, cleared by Stop and trips *)
    Retardo1 : TON;                      (* delay on bob1 *)
    pre1 : TIME := T#2s;                 (* delay preset *)
    bob2 : BOOL;                         (* bob1 TRUE for pre1: releases integrator and set-point *)
    efe1 : TIME;                         (* elapsed delay *)
END_VAR
VAR CONSTANT
    X_ZERO : INT := 5850;                (* counts at x = 0 *)
    X_COUNTS_PER_M : REAL := 21000.0;    (* 210 counts/cm *)
    TH_ZERO : INT := 4750;               (* counts with the rod upright *)
    TH_RAD_PER_COUNT : REAL := 5.934119E-4;  (* 340 deg / 10000 counts, in rad *)
    U_MAX : REAL := 10.0;                (* V, the analog output range *)
    MV_PER_VOLT : REAL := 1000.0;        (* motor counts per volt *)
    SETPOINT_LIMIT : REAL := 0.10;       (* m: the set-point is kept inside +-10 cm *)
    TWO_PI : REAL := 6.2831853;
    MAX_SCAN_GAP : TIME := T#200ms;      (* 20 scans without the program: the loop opens *)
    AUTO_START_WINDOW : TIME := T#5s;    (* AutoStart acts only this long after power-up *)
    START_COUNTS : INT := 88;            (* 3 deg of rod: a start needs the rod this near upright *)
END_VAR

(* ---- 1. operator commands -------------------------------------------------------------------
   bob1 is the run permission: the loop is closed while it is TRUE. A rising edge of Start sets
   it; Stop clears it, and so does a limit trip (Appendix C, below), after which the loop stays
   open until the next Start, as a real machine needs an operator to restart it after a trip.
   A start needs the rod held within 3 degrees of upright (RodUp): from rest at more than about
   3 degrees the catch runs the cart past the travel limits.
   AutoStart starts the loop once by itself after power-up, on the first scan with RodUp, if that
   comes within AUTO_START_WINDOW: the field I/O may deliver its first readings (zeros until then)
   a few scans after the PLC starts, and a rod stood up by hand long after power-up must not start
   the motor on its own.
   A PLC back from STOP (or stalled) finds its filter and integrators out of date and the rod
   anywhere: more than MAX_SCAN_GAP since the previous scan clears bob1 too (ScanGap is restarted
   at the end of every scan, so here its ET is the time since the previous scan). *)
ScanGap(IN := TRUE, PT := T#1h);
Paused := ScanGap.ET > MAX_SCAN_GAP;
PowerUp(IN := TRUE, PT := AUTO_START_WINDOW);
RodUp := ABS(IN_Haste_Analogica - TH_ZERO) <= START_COUNTS;
AutoGo := AutoStart AND NOT AutoDone AND NOT PowerUp.Q AND RodUp;
IF AutoGo THEN
    AutoDone := TRUE;
END_IF;
StartEdge(CLK := Start OR AutoGo);
IF StartEdge.Q AND RodUp AND NOT Stop THEN
    bob1 := TRUE;
    StopCause := STOP_NONE;
END_IF;
IF bob1 AND Stop THEN
    StopCause := STOP_OPERATOR;
ELSIF bob1 AND Paused THEN
    StopCause := STOP_SCAN_GAP;
END_IF;
IF Stop OR Paused THEN
    bob1 := FALSE;
END_IF;
Starting := bob1 AND NOT Running;        (* Running still holds the last scan's state here *)
Running := bob1;

(* ---- 2. scaling: volts (counts) to metres and radians ---- *)
x := INT_TO_REAL(IN_Carro_Analogical - X_ZERO) / X_COUNTS_PER_M;
theta := INT_TO_REAL(IN_Haste_Analogica - TH_ZERO) * TH_RAD_PER_COUNT;

(* ---- 3. estimated states (rung group "Derivador" of Appendix A) ----
   Both blocks run on the scan's real elapsed time (CYCLE = T#0s) and restart at rest while the
   loop is open and on the start scan itself, so a start begins with x' = 0 and beta = 0 whatever
   the readings were before it (zeros from an I/O not yet connected would look like a huge x',
   and one scan of a wrong theta moves beta enough for K2 to ask tens of volts). *)
Derivador(RESET := NOT Running OR Starting, XIN := x, TAU := T#50ms, K := 1.0);
x_dot := Derivador.XOUT;
BetaIntegral(RUN := Running, R1 := NOT Running OR Starting, XIN := theta, X0 := 0.0);
beta := BetaIntegral.XOUT;

(* ---- 4. set-point ----
   Until bob2 (pre1 after the start) the cart is held at SetpointBase: the rod is caught first. *)
SineOn := bob2 AND SetpointMode = SP_SINE;
SineTime(RUN := SineOn, R1 := NOT SineOn, XIN := 1.0);
IF NOT bob2 OR SetpointMode = SP_HOLD THEN
    Setpoint := SetpointBase;
ELSIF SetpointMode = SP_STEP THEN
    Setpoint := SetpointBase + SetpointAmplitude;
ELSIF SetpointPeriod > 0.1 THEN
    Setpoint := SetpointBase + SetpointAmplitude * SIN(TWO_PI * SineTime.XOUT / SetpointPeriod);
ELSE
    Setpoint := SetpointBase;
END_IF;
Setpoint := LIMIT(-SETPOINT_LIMIT, Setpoint, SETPOINT_LIMIT);

(* ---- 5. control law (rung group "Controlador") ----
   The position integrator runs once bob2 is on (after the catch transient) and holds while the
   clamp is active (no wind-up against the -10..+10 V limit). *)
RefModel(RESET := NOT bob2, XIN := Setpoint, TAU := T#500ms);
PositionIntegral(RUN := bob2 AND NOT Saturated, R1 := NOT Running, XIN := x - RefModel.XOUT, X0 := 0.0);
xi := PositionIntegral.XOUT;
u := -(K1 * (x - Setpoint) + K2 * beta + K3 * x_dot + K4 * theta) - KI * xi;
Saturated := Running AND ABS(u) >= U_MAX;  (* a stopped loop drives 0 V: nothing is clamped *)
u := LIMIT(-U_MAX, u, U_MAX);
IF NOT Running THEN
    u := 0.0;
END_IF;
motor := REAL_TO_INT(u * MV_PER_VOLT);

WasRunning := bob1;                      (* to tell below whether Appendix C opened the loop *)

(* ---- 6. Appendix C, as printed (only the OCR's 'l' for '1' fixed): the travel limits ----
   2700 and 9000 counts are -15 and +15 cm of the cart; 2000 and 7500 are about -93 and +93 deg
   of the rod (a rod that has fallen over, or a broken pot reading 0 or 10000). *)

(*Comando para estabelecer limites do carro e da haste*)

IF (IN_Carro_Analogical < 2700 or IN_Carro_Analogical > 9000)
THEN
bob1 := false;
END_IF;

IF (IN_Haste_Analogica < 2000 or IN_Haste_Analogica > 7500)
THEN
bob1 := false;
END_IF;

IF bob1=false
THEN
motor := 0;
END_IF;


Retardo1 (IN :=bob1 (*BOOL*),
PT :=pre1 (*TIME*),
Q =>bob2(*BOOL*),
ET =>efe1 (*TIME*));

(* ---- why the loop opened, for the HMI ----
   A lost device's inputs read 0 (docs/project-file.md, comm loss), which would look like the cart
   beyond its -15 cm limit; but the rail's end stops keep the cart pot above 2400 counts, so both
   pots at 0 at once is no position of the rig: the I/O is lost. *)
IF WasRunning AND NOT bob1 THEN
    IF IN_Carro_Analogical = 0 AND IN_Haste_Analogica = 0 THEN
        StopCause := STOP_COMM_LOSS;
    ELSIF IN_Carro_Analogical < 2700 OR IN_Carro_Analogical > 9000 THEN
        StopCause := STOP_CART_LIMIT;
    ELSE
        StopCause := STOP_ROD_LIMIT;
    END_IF;
END_IF;

(* ---- drive enable: off when stopped or tripped (the drive then applies 0 V) ---- *)
Running := bob1;
DriveEnable := bob1;

(* ---- ScanGap starts timing again from this scan ---- *)
ScanGap(IN := FALSE);
ScanGap(IN := TRUE);
END_PROGRAM

(* 10 ms: the runtime's default period. At 10 ms the whole loop (filter and integrators included)
   keeps its designed poles within a few percent of a 5 ms loop and stays stable with up to 20 ms
   of I/O latency (docs/silva2013-controller.md). The blocks use the real elapsed time, so a new
   period needs no change in the law, only a new stability check (tests/control): at 20 ms one
   scan of latency already makes the loop unstable. *)
CONFIGURATION BENCH
RESOURCE CPU ON PLC
    TASK CONTROL (INTERVAL := T#10ms, PRIORITY := 0);
    PROGRAM pendulum WITH CONTROL : SILVA2013;
END_RESOURCE
END_CONFIGURATION
