# How an atlas node off the searched lattice is solved (atlas.searched; jaxpallet.build_atlas):
# its best candidates from the lattice's atlas (the interpolation of its cell's corners,
# their basins) refined on the refinement's grid, max(300, 4 M) samples, a continuation
# from near the exact model: the candidates start within a few per cent of the node's
# minimum, in its basin.
sign_widths: [0.3, 0.1, 0.03, 0.01]
abs_widths: [0.3, 0.1, 0.03, 0.01]
iterations: 300
memory: 200
tolerance: 1.0e-10  # on |∇ merit|, merit = E / E0 (+ penalties): energy in units of the start's, per unit of z
al_rounds: 3
