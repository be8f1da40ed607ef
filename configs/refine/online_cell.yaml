# The online planner's refinement of a call with obstacles (jaxpallet.Planner(obstacles=...)):
# configs/refine/online.yaml with five augmented-Lagrangian rounds a stage instead of three.
# A loaded move ends 5 cm (the margin) above the cases beside its place, and its minimum
# rides the margin down to it: after three rounds the answer was inside the margin by up to
# 0.5 mm over its last 0.2 s on 13 of the default pallet's 40 loaded moves (the dense check
# refuses it), after five on none (no deadline; experiments/bench/online.py).
sign_widths: [0.05, 0.01]
abs_widths: [0.05, 0.01]
iterations: 35
memory: 30
tolerance: 1.0e-9  # on |∇ merit|, merit = E / E0 (+ penalties): energy in units of the start's, per unit of z
al_rounds: 5
