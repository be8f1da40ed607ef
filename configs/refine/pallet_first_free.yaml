# The refinement of a pallet's first answer's moves without the cell (experiment=pallet's
# planning.first.free_refine, experiment=pallet_fast's planning.free_refine): the warm
# refinement (configs/refine/pallet.yaml) with half its steps a stage.
sign_widths: [0.3, 0.1, 0.03, 0.01]
abs_widths: [0.3, 0.1, 0.03, 0.01]
iterations: 150
memory: 60
tolerance: 1.0e-10  # on |∇ merit|, merit = E / E0 (+ penalties): energy in units of the start's, per unit of z
al_rounds: 3
