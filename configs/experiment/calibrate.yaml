# @package _global_
# Fit the parameters the paper leaves out to its 3-4-5 figures (docs/reference/model.md §6):
#   python -m jaxpallet experiment=calibrate      (or make calibrate)
job: calibrate
calibrate:
  samples: 1000          # midpoint cells for the 3-4-5 energies
  write: true            # write configs/robot/<robot.calibration>
  unknowns:              # start values; bounds come from the robot config
    bodies.turret_izz:
      initial: 20.0
      # The 3-4-5 figures hardly depend on I_zz (waist torque keeps its sign), so a
      # prior holds it near a physical estimate: 486 kg with a 0.2 m radius of gyration.
      prior_mean: 20.0
      prior_std: 10.0
    bodies.balancing_weight: {initial: 50.0}
    spring.preload: {initial: 3000.0}
    drive.winding_resistance: {initial: 0.5}
  targets:               # J; weight 0 = reported, not fitted
    waist:
      # Unreachable: waist friction alone (896 J, eq 26-27) exceeds the paper's 799 J
      # dissipation and depends on no fitted parameter.
      mechanical:  {value: 837.0672, weight: 0.0, source: "Table 11"}
      total:       {value: 841.11,   weight: 0.0, source: "Table 16"}
      dissipation: {value: 799.20,   weight: 0.0, source: "Table 16"}
    shoulder:
      mechanical:  {value: 103.0638, weight: 1.0, source: "Table 11"}
      total:       {value: 109.50,   weight: 1.0, source: "Table 16"}
      dissipation: {value: 77.210,   weight: 1.0, source: "Table 16"}
    elbow:
      mechanical:  {value: 104.6278, weight: 1.0, source: "Table 11"}
      total:       {value: 105.34,   weight: 1.0, source: "Table 16"}
      dissipation: {value: 17.925,   weight: 1.0, source: "Table 16"}
