# Which of the robot's limits a search enforces (robot.limits holds the ratings, docs/reference/model.md §9).
# Every result is checked against all of them anyway (results.json: `limits`).
#   python -m jaxpallet limits.jerk_vs_345=2            # also bound jerk at 2 x the 3-4-5 law's
#   python -m jaxpallet limits=none                     # enforce nothing (the paper's search)
speed: true            # the motors' maximum speed
torque: true           # the motors' peak torque and the reducers' allowable torque
rms: true              # the motors' rated (RMS) torque over the motion
jerk: null             # rad/s³: one number for every joint, or [waist, shoulder, elbow]; null: none
jerk_vs_345: null      # a ratio to the 3-4-5 law's own peak jerk (60 |Δθ| / T³) per joint; null: none
boundary_jerk: free    # free | zero (zero jerk at both ends: 2 more constraints per joint)
tolerance: 1.0e-3      # feasible: every peak within (1 + tolerance) x its bound, on the dense grid
margin: 0.0            # aim this far (relative) under each enforced bound
dense_factor: 8        # the feasibility grid is 8 x denser than the report grid (ends included)
