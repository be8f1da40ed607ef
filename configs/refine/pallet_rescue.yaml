# The refinement of a pallet's transfer that the warm-start rule rejected (experiment=pallet,
# planning.rounds): a continuation from wider smoothing widths than the first round's, so
# that it can leave the basin of its start (a start from free space that runs through the
# stack, or a neighbour's), from the move's own answer and its neighbours' answers.
sign_widths: [3.0, 1.0, 0.3, 0.1, 0.03, 0.01]
abs_widths: [3.0, 1.0, 0.3, 0.1, 0.03, 0.01]
iterations: 300
memory: 60
tolerance: 1.0e-10  # on |∇ merit|, merit = E / E0 (+ penalties): energy in units of the start's, per unit of z
al_rounds: 3
