# MD1200-YJ palletizing robot (Tianjin University), the model of docs/reference/model.md.
#
# Every parameter is {value, unit, source}. SI units throughout (m, rad, s, kg, N·m, J).
# source is one of
#   "Table N" / "eq N" / "§N"  taken from the paper,
#   assumed                     not in the paper, chosen as docs/reference/model.md says,
#   calibrated                  fitted by `python -m jaxpallet.calibrate`; `value: null`
#                               here, the fitted value is read from the file named by
#                               `calibration` (with its provenance). A value set here
#                               (or on the command line) wins over the calibration file.
#
# Bodies without a mass in the paper (the two attitude-hold links and the tripod) are
# left out of the dynamics, as docs/reference/model.md §2 says.
name: md1200yj
calibration: calibration/md1200yj.yaml
overrides: null   # a YAML file of {section.key: value} applied over this config (e.g. identified friction)
gravity: {value: 9.81, unit: m/s^2, source: "docs/reference/model.md §2"}

geometry:
  # Only a + e_r = 0.500 m and h - e_z = 0.372 m matter for kinematics (Tables 9/10).
  shoulder_radius:     {value: 0.25,  unit: m, source: assumed, note: "a, waist axis to shoulder axis"}
  shoulder_height:     {value: 0.80,  unit: m, source: assumed, note: "h, base to shoulder axis"}
  flange_radius:       {value: 0.25,  unit: m, source: assumed, note: "e_r, wrist to tool point, radial"}
  flange_drop:         {value: 0.428, unit: m, source: assumed, note: "e_z, wrist to tool point, down"}
  big_arm_length:      {value: 1.2,   unit: m, source: "Table 6"}
  forearm_length:      {value: 1.2,   unit: m, source: "Table 6"}
  drive_arm_length:    {value: 0.36,  unit: m, source: "Table 6"}
  driving_link_length: {value: 1.2,   unit: m, source: "Table 6"}

bodies:
  turret_mass:        {value: 486.085,  unit: kg, source: "Table 8", note: "waist joint; COM on the waist axis"}
  turret_izz:         {value: null,     unit: kg m^2, source: calibrated, bounds: [5.0, 200.0]}
  big_arm_mass:       {value: 107.105,  unit: kg, source: "Table 8", note: "slender rod S->E"}
  forearm_mass:       {value: 67.202,   unit: kg, source: "Table 8", note: "slender rod E->W"}
  drive_arm_mass:     {value: 13.513,   unit: kg, source: "Table 8", note: "slender rod S->D"}
  driving_link_mass:  {value: 31.107,   unit: kg, source: "Table 8", note: "slender rod D->D+(E-S)"}
  end_effector_mass:  {value: 31.10716, unit: kg, source: "Table 8", note: "point mass at the tool point"}
  balancing_weight:   {value: null,     unit: kg, source: calibrated, bounds: [0.0, 150.0], note: "point mass at D"}

friction:
  # Stribeck law f(w) = (Mfc + (Mfs - Mfc) exp(-(w/ws)^2)) sgn(w) + sigma w on each shaft of
  # the reducer (eq 10, 19, 23), referred to the motor shaft (eq 22, 26-27, 29, 35).
  # The paper's labels are swapped: Mfs (static) is the level at w = 0, Mfc at speed.
  # Order: waist, shoulder, elbow. Table 2 (waist), Table 3 (shoulder), Table 4 (elbow).
  coulomb:            {value: [0.827, 0.565, 0.015],  unit: N m, source: "Tables 2-4 (Mfc)"}
  static:             {value: [1.276, 3.031, 0.259],  unit: N m, source: "Tables 2-4 (Mfs)"}
  stribeck_velocity:  {value: [15.271, 26.103, 16.703], unit: rad/s, source: "Tables 2-4 (ws, motor shaft)"}
  viscous:            {value: [0.056, 0.057, 0.0066], unit: N m s/rad, source: "Tables 2-4 (sigma)"}

drive:
  gear_ratio:         {value: [139.1, 171.0, 171.0], unit: "1", source: "Table 7", note: "joint ratio n for F_S = tau_f n (eq 36) and tau_motor = tau / n (eq 51)"}
  # Reducer stages from the motor side, for friction only: shaft speeds are
  # n11*n12*w, n12*w, w for the waist (eq 26-27) and n*w, w for shoulder and elbow (eq 29, 35).
  waist_stages:       {value: [3.91, 35.61], unit: "1", source: "§2.2.2 (n11, n12)"}
  shoulder_stages:    {value: [171.0], unit: "1", source: "§2.2.2 (n2)"}
  elbow_stages:       {value: [171.0], unit: "1", source: "§2.2.2 (n3)"}
  # Sign of each shaft's friction in the sum, motor shaft first. The paper prints a minus
  # on the waist's intermediate shaft (eq 26): [1, -1, 1] gives 896.2 J of waist friction
  # on the 3-4-5 task; the dissipative reading [1, 1, 1] gives 1096.8 J.
  waist_stage_signs:    {value: [1.0, -1.0, 1.0], unit: "1", source: "eq 26-27 as printed"}
  shoulder_stage_signs: {value: [1.0, 1.0], unit: "1", source: "eq 29"}
  elbow_stage_signs:    {value: [1.0, 1.0], unit: "1", source: "eq 35"}
  torque_constant:    {value: [2.37, 2.37, 2.37], unit: N m/A, source: "Table 7"}
  winding_resistance: {value: null, unit: ohm, source: calibrated, bounds: [0.05, 5.0], note: "one motor type, one R (eq 53)"}

spring:
  # Balance spring cylinder on the shoulder (eq 38-49, Table 5).
  inner_ring_stiffness: {value: 288.0e3, unit: N/m, source: "Table 5"}
  inner_coils:          {value: 22.0,    unit: "1", source: "Table 5"}
  outer_ring_stiffness: {value: 375.0e3, unit: N/m, source: "Table 5"}
  outer_coils:          {value: 16.0,    unit: "1", source: "Table 5"}
  base_distance:        {value: 0.23,    unit: m, source: "§2.2.3 (d)"}
  arm_distance:         {value: 0.6,     unit: m, source: assumed, note: "pivot B on the big arm (the paper's L2 in eq 44)"}
  preload:              {value: null,    unit: N, source: calibrated, bounds: [0.0, 10000.0], note: "F0, eq 41-43"}

limits:
  # What the robot can do (docs/reference/model.md §9); the energy model has none, so a search enforces
  # these (see the root config's `limits:` block) and every result is checked against them.
  # Motor (Table 7: 5.5 kW, k_t 2.37 N·m/A): rated speed 1500 rpm = 157.1 rad/s, so rated
  # torque 5500 W / 157.1 rad/s = 35.0 N·m; peak 2.5 x rated; maximum speed 2000 rpm.
  motor_max_speed:     {value: [209.44, 209.44, 209.44], unit: rad/s, source: assumed, note: "2000 rpm on the motor shaft: 86 °/s at the waist (n 139.1), 70 °/s at shoulder and elbow (n 171)"}
  motor_peak_torque:   {value: [87.5, 87.5, 87.5], unit: N m, source: assumed, note: "2.5 x the rated torque, motor side"}
  motor_rated_torque:  {value: [35.0, 35.0, 35.0], unit: N m, source: assumed, note: "5500 W / 157.1 rad/s, motor side; the RMS over a motion may not exceed it"}
  # Reducers, joint side (typical catalogue ratings): waist RV-320C, shoulder and elbow
  # RV-160E; allowable acceleration/deceleration torque (rated 3136 and 1568 N·m).
  reducer_peak_torque: {value: [7840.0, 3920.0, 3920.0], unit: N m, source: assumed, note: "allowable acceleration torque, joint side: RV-320C, RV-160E, RV-160E"}
  # No absolute jerk rating (docs/reference/model.md §9): .inf is none. Bounds for a run are set in the
  # root config (limits.jerk, limits.jerk_vs_345).
  jerk:                {value: [.inf, .inf, .inf], unit: rad/s^3, source: "none (docs/reference/model.md §9)"}

ranges:
  # The joints' ranges in this model's angles (docs/reference/model.md §1, §11): θ1 waist, θ2 big-arm
  # elevation, θ3 absolute forearm angle, θ3 - θ2 the parallelogram's relative angle (past
  # its range the links meet), θ4 the tool's yaw relative to the waist. Every pose of the
  # paper's task and of the default pallet lies inside (θ2 40-101°, θ3 115-198°, θ3 - θ2 47-144°).
  low:  {value: [-3.141592653589793, 0.2617993877991494, 1.3089969389957472, 0.3490658503988659, -6.283185307179586], unit: rad, source: assumed, note: "-180°, 15°, 75°, 20°, -360°"}
  high: {value: [3.141592653589793, 2.443460952792061, 4.101523742186674, 2.8797932657906435, 6.283185307179586], unit: rad, source: assumed, note: "180°, 140°, 235°, 165°, 360°"}
