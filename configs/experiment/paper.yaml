# @package _global_
# The paper's comparison (Table 16, Figures 19-26) on the paper's task, and what a robot
# could run:  `make run` runs this.
# - 3-4-5 and 4-5-6-7: the polynomial baselines;
# - M0 = 8 and 600 with the paper's GA settings, as in the paper: no limits enforced
#   (each result is still checked against them);
# - M0 = 8 and 600 with the best preset (configs/search/best.yaml: a portfolio of L-BFGS
#   continuations, the default of jaxpallet.optimize), under the robot's default limits
#   (motor speed and torque, reducer torque);
# - M0 = 20 with the peak jerk of every joint at most 2 x the 3-4-5 law's, as well.
job: optimize
runs:
  - {name: "3-4-5", trajectory: poly345}
  - {name: "4-5-6-7", trajectory: poly4567}
  - {name: "M0=8 ga_paper", trajectory: {law: fourier, M: 8}, search: ga_paper, limits: none}
  - {name: "M0=600 ga_paper", trajectory: {law: fourier, M: 600}, search: ga_paper, limits: none}
  - {name: "M0=8 best", trajectory: {law: fourier, M: 8}, search: best}
  - {name: "M0=600 best", trajectory: {law: fourier, M: 600}, search: best}
  - {name: "M0=20 jerk<=2x", trajectory: {law: fourier, M: 20}, search: gradient_jerk, limits: {jerk_vs_345: 2}}
