# The online planner's refinement (jaxpallet.Planner): a short continuation at small
# smoothing widths on the coarse grid, run on the best candidates side by side (a core each); the
# atlas's starts are near a minimum already. Each call sets an evaluation budget from the
# time left to its deadline (evaluations: 0 here, no budget of its own); the steps below
# are the most a call takes when time allows.
sign_widths: [0.05, 0.01]
abs_widths: [0.05, 0.01]
iterations: 35
memory: 30
tolerance: 1.0e-9  # on |∇ merit|, merit = E / E0 (+ penalties): energy in units of the start's, per unit of z
al_rounds: 3
