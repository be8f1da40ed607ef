# @package _global_
# The energy-jerk front (the paper's open problem): at one order M, the optimum under a
# peak-jerk bound per joint of r x the 3-4-5 law's own (torque and speed limits on), for
# each r in turn, each warm-started from the optimum of the previous (tighter) bound:
#   python -m jaxpallet experiment=jerk_front
#   python -m jaxpallet experiment=jerk_front jerk_front.M=50 'jerk_front.bounds=[1,2,4,null]'
defaults:
  - /search@jerk_front.bounded: gradient_jerk   # the bounded points
  - override /search: gradient                  # the unbounded point

job: jerk_front
jerk_front:
  M: 20
  bounds: [1, 1.5, 2, 3, 5, 10, null]   # x the 3-4-5 peak jerk; null: no jerk bound (torque, speed limits only)
  samples: null                         # midpoint cells; null: max(1000, 8 M)

hydra:
  run:
    dir: outputs/jerk_front/${now:%Y-%m-%d_%H-%M-%S}
