# The fresh continuation of a pallet's transfer that no warm start served (planning.fresh,
# on in experiment=pallet_fast): from the better of the 3-4-5 and 4-5-6-7 paths, smoothing
# widths 100 -> 0.01 in 6 geometric stages of 450 steps, on planning.fresh_samples midpoint
# cells (300). A warm start from free space can sit on the wrong side of the stack (the top
# layer's moves: +5 to +11% above their optimum); from the widest widths the path finds the
# side the best preset finds: on the nine moves of the default pallet the warm starts missed,
# within 0.43% of optimize's (8 stages of 600 steps: 0.13%; on 150 or 200 cells it fails),
# about 2 s a move on a core, a tenth of the best preset's work.
sign_widths: [100.0, 15.849, 2.5119, 0.39811, 0.063096, 0.01]
abs_widths: [100.0, 15.849, 2.5119, 0.39811, 0.063096, 0.01]
iterations: 450
memory: 200
tolerance: 1.0e-10  # on |∇ merit|, merit = E / E0 (+ penalties): energy in units of the start's, per unit of z
al_rounds: 3
