# The online planner's refinement (jaxpallet.Planner): a short continuation at small
# smoothing widths on the coarse grid, run on the best candidates side by side; the
# atlas's starts are near a minimum already. Its length bounds a call's latency.
sign_widths: [0.05, 0.01]
abs_widths: [0.05, 0.01]
iterations: 35
memory: 30
tolerance: 1.0e-9
al_rounds: 3
