(* silva2013.ld - the state feedback of Silva (UNESP 2013) in ladder, rung for rung the ST program.

   The seed's Appendix A drew the controller as ladder in three rung groups: Derivador (the
   derivative filter), Controlador (the state-feedback law) and Inicio_Conversor (the start of the
   A/D conversion: here the scaling of the pot counts), plus the travel limits of Appendix C. This
   file is ladder_programs/silva2013.st written as rungs: the same declarations, the same order of
   operations, the same blocks, so both behave identically on the rig (tests/ladder/test_silva2013.py
   runs them in lockstep and compares the trajectories sample by sample). The design, the gains and
   their units are explained in silva2013.st and docs/silva2013-controller.md; the ladder
   instructions in docs/ladder.md. *)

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

(* ==== operator commands: bob1 is the run permission (see silva2013.st, 1.) ==== *)

(* ScanGap's ET is the time since the previous scan: it is restarted at the end of every scan *)
TON(ScanGap, PT := T#1h);

(* more than MAX_SCAN_GAP since the previous scan: the PLC was stopped or stalled *)
GRT(ScanGap.ET, MAX_SCAN_GAP) OTE(Paused);

(* time since power-up, for the automatic start *)
TON(PowerUp, PT := AUTO_START_WINDOW);

(* the rod is within START_COUNTS of upright *)
LEQ(ABS(IN_Haste_Analogica - TH_ZERO), START_COUNTS) OTE(RodUp);

(* the automatic start: once, within the window after power-up, with the rod up *)
XIC(AutoStart) XIO(AutoDone) XIO(PowerUp.Q) XIC(RodUp) OTE(AutoGo);
XIC(AutoGo) OTL(AutoDone);

(* a rising edge of Start, or the automatic start *)
[XIC(Start) ,XIC(AutoGo) ] R_TRIG(StartEdge);

(* start: the loop closes if the rod is up and Stop is not pressed *)
XIC(StartEdge.Q) XIC(RodUp) XIO(Stop) [OTL(bob1) ,MOV(STOP_NONE, StopCause) ];

(* why the loop opens: the operator, or a scan gap *)
XIC(bob1) [XIC(Stop) MOV(STOP_OPERATOR, StopCause) ,XIO(Stop) XIC(Paused) MOV(STOP_SCAN_GAP, StopCause) ];

(* stop *)
[XIC(Stop) ,XIC(Paused) ] OTU(bob1);

(* the first scan of a run (Running still holds the last scan's state here), then Running *)
XIC(bob1) XIO(Running) OTE(Starting);
XIC(bob1) OTE(Running);

(* ==== Inicio_Conversor: pot counts to metres and radians ==== *)

(* cart position x, m *)
CPT(x, INT_TO_REAL(IN_Carro_Analogical - X_ZERO) / X_COUNTS_PER_M);

(* rod angle theta, rad *)
CPT(theta, INT_TO_REAL(IN_Haste_Analogica - TH_ZERO) * TH_RAD_PER_COUNT);

(* ==== Derivador: the states the PLC cannot measure ==== *)

(* x' from the derivative filter 20 s/(s + 20), reset while the loop is open and on the start scan *)
[XIO(Running) ,XIC(Starting) ] DERIV_FILTER(Derivador, XIN := x, TAU := T#50ms, K := 1.0);
MOV(Derivador.XOUT, x_dot);

(* beta, the integral of theta, runs while the loop is closed *)
XIC(Running) INTEGRAL(BetaIntegral, R1 := NOT Running OR Starting, XIN := theta, X0 := 0.0);
MOV(BetaIntegral.XOUT, beta);

(* ==== the set-point: held until bob2, then HOLD, STEP or SINE ==== *)

XIC(bob2) EQU(SetpointMode, SP_SINE) OTE(SineOn);
XIC(SineOn) INTEGRAL(SineTime, R1 := NOT SineOn, XIN := 1.0);

(* HOLD, and the cart held at the base until bob2 *)
MOV(SetpointBase, Setpoint);

(* STEP and SINE once bob2 is on *)
XIC(bob2) [EQU(SetpointMode, SP_STEP) CPT(Setpoint, SetpointBase + SetpointAmplitude) ,EQU(SetpointMode, SP_SINE) GRT(SetpointPeriod, 0.1) CPT(Setpoint, SetpointBase + SetpointAmplitude * SIN(TWO_PI * SineTime.XOUT / SetpointPeriod)) ];

(* the set-point is kept inside +-SETPOINT_LIMIT *)
LIMIT(-SETPOINT_LIMIT, Setpoint, SETPOINT_LIMIT, OUT => Setpoint);

(* ==== Controlador: the state-feedback law ==== *)

(* the set-point as the state feedback follows it (reset until bob2) *)
XIO(bob2) LAG(RefModel, XIN := Setpoint, TAU := T#500ms);

(* xi, the integral of the position error: runs once bob2 is on, holds while the clamp is active *)
XIC(bob2) XIO(Saturated) INTEGRAL(PositionIntegral, R1 := NOT Running, XIN := x - RefModel.XOUT, X0 := 0.0);
MOV(PositionIntegral.XOUT, xi);

(* u = -K X - KI xi *)
CPT(u, -(K1 * (x - Setpoint) + K2 * beta + K3 * x_dot + K4 * theta) - KI * xi);

(* the clamp to -U_MAX..U_MAX, and 0 V while the loop is open *)
XIC(Running) GEQ(ABS(u), U_MAX) OTE(Saturated);
LIMIT(-U_MAX, u, U_MAX, OUT => u);
XIO(Running) MOV(0.0, u);

(* volts to the analog output's mV counts *)
CPT(motor, REAL_TO_INT(u * MV_PER_VOLT));

(* to tell below whether the travel limits opened the loop *)
XIC(bob1) OTE(WasRunning);

(* ==== Appendix C: the travel limits of the cart and the rod ==== *)

(*Comando para estabelecer limites do carro e da haste*)
[LES(IN_Carro_Analogical, 2700) ,GRT(IN_Carro_Analogical, 9000) ] OTU(bob1);
[LES(IN_Haste_Analogica, 2000) ,GRT(IN_Haste_Analogica, 7500) ] OTU(bob1);
XIO(bob1) MOV(0, motor);

(* Retardo1: bob2 once bob1 has been on for pre1 *)
XIC(bob1) TON(Retardo1, PT := pre1, ET => efe1) OTE(bob2);

(* why the loop opened, for the HMI *)
XIC(WasRunning) XIO(bob1) [[LES(IN_Carro_Analogical, 2700) ,GRT(IN_Carro_Analogical, 9000) ] MOV(STOP_CART_LIMIT, StopCause) ,GEQ(IN_Carro_Analogical, 2700) LEQ(IN_Carro_Analogical, 9000) MOV(STOP_ROD_LIMIT, StopCause) ];

(* both pots at 0 at once is no position of the rig: the I/O is lost (its inputs read 0), not the cart limit *)
XIC(WasRunning) XIO(bob1) EQU(IN_Carro_Analogical, 0) EQU(IN_Haste_Analogica, 0) MOV(STOP_COMM_LOSS, StopCause);

(* drive enable: off when stopped or tripped (the drive then applies 0 V) *)
XIC(bob1) OTE(Running) OTE(DriveEnable);

(* ScanGap starts timing again from this scan: one scan with IN off, then on *)
XIC(FALSE) TON(ScanGap);
TON(ScanGap);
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
