# @package _global_
# The least energy of the task against its duration: the shortest duration at which the
# robot's default limits can be met (bisection), then 12 durations up to 2.5 x that, each
# optimised (M = 8, gradient) beside the 3-4-5 and 4-5-6-7 laws.
#   python -m jaxpallet experiment=time_energy time_energy.steps=20
job: time_energy
defaults:
  - override /search: gradient
trajectory:
  law: fourier
  M: 8
time_energy:
  steps: 12        # durations from T_min to span x T_min
  span: 2.5
  tolerance: 0.01  # the bisection's relative precision on T_min
