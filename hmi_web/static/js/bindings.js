// Which tags of the bench each screen element shows: the first name the catalog has wins, so the
// page works with the rig's truth values (--plant) and falls back to the PLC's own measurements:
// the silva2013 program's (PENDULUM.*), then the IP02 programs' (quanser_ip02.st and
// quanser_ip02_fuzzy.st, whose variables are tags without an instance prefix).

export const MIMIC = {
  x: ["RIG.X", "PENDULUM.X", "X"],
  theta: ["RIG.THETA", "PENDULUM.THETA", "ALPHA"],
  volts: ["RIG.VOLTS", "PENDULUM.U", "U"],
  q1: ["RIG.Q1"], // an ECP rig's first two coordinates (rad or m)
  q2: ["RIG.Q2"],
  setpoint: ["PENDULUM.SETPOINT", "SETPOINT"],
  endNeg: ["RIG.END_STOP_NEG"],
  endPos: ["RIG.END_STOP_POS"],
  fell: ["RIG.ROD_FELL", "FALLEN"], // the ecp505 program's Fallen
  lostMaster: ["RIG.LOST_MASTER"],
  atStop: ["RIG.AT_STOP"], // an ECP rig against its mechanical stop
  running: ["PENDULUM.RUNNING", "ENABLED", "ENABLE"], // the ECP programs' Enable
  saturated: ["PENDULUM.SATURATED", "SATURATED"],
  controllerFault: ["CONTROLLERFAULT"], // the ECP programs' GENERAL_FORM refused its polynomials
  mode: ["PENDULUM.SETPOINTMODE", "SETPOINTMODE"],
  // the ECP programs' readouts (ladder_programs/ecp*.st): encoders in counts, effort, commanded position
  encoder1: ["POSITION1", "ANGLE", "ENCODER1"],
  encoder2: ["POSITION2", "ROD", "ENCODER2", "ENCODER3"],
  effort: ["EFFORTVOLTS"],
  commanded: ["COMMANDED"],
};

// Default trend pens: x in cm, theta in degrees, u in volts.
export const DEFAULT_PENS = [
  ["PENDULUM.X", "X", "RIG.X"],
  ["PENDULUM.THETA", "ALPHA", "RIG.THETA"],
  ["PENDULUM.U", "U", "RIG.VOLTS"],
];

export const OPERATOR = {
  start: ["PENDULUM.START"],
  stop: ["PENDULUM.STOP"],
  running: ["PENDULUM.RUNNING", "ENABLED"],
  mode: ["PENDULUM.SETPOINTMODE", "SETPOINTMODE"],
  base: ["PENDULUM.SETPOINTBASE", "SETPOINTBASE"],
  amplitude: ["PENDULUM.SETPOINTAMPLITUDE", "SETPOINTAMPLITUDE"],
  period: ["PENDULUM.SETPOINTPERIOD", "SETPOINTPERIOD"],
  setpoint: ["PENDULUM.SETPOINT", "SETPOINT"],
  // the fuzzy IP02 program: the controller-enable and S3's disturbance pulses
  armed: ["ARMED"],
  activation: ["ACTIVATIONDEG"],
  anglePulse: ["ANGLEDISTURBANCE"],
  voltagePulse: ["VOLTAGEDISTURBANCE"],
};

// An optional trend pen group: the fuzzy program's 16 normalised memberships (which rules are active).
export const PEN_GROUPS = {
  memberships: Array.from({ length: 16 }, (_, i) => `H[${i + 1}]`),
};
