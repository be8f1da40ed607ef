# Enforce none of the robot's limits (the paper's unconstrained search). Results are still
# checked against them and say whether the robot could run them.
defaults:
  - default
  - _self_

speed: false
torque: false
rms: false
