# Gradient refinement alone (optax L-BFGS), from the 3-4-5 path (or a warm start in a
# sweep): smoothed sgn and |·| with widths shrinking stage by stage (continuation); the
# energy reported is always the exact model's.
name: gradient
strategy: none
init: poly345
refine:
  optimizer: lbfgs
  sign_widths: [20.0, 5.0, 1.0, 0.25]   # motor-shaft rad/s, per stage
  abs_widths: [20.0, 5.0, 1.0, 0.25]    # W, per stage
  iterations: 300                       # L-BFGS steps per stage, at most
  tolerance: 1.0e-6                     # stop a stage when |gradient| falls below
