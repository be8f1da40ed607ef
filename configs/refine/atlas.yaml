# How an atlas node is refined from each answer of its nearest solved neighbour
# (experiment=atlas, jaxpallet.build_atlas), on the report grid.
sign_widths: [1.0, 0.3, 0.1, 0.03, 0.01]
abs_widths: [1.0, 0.3, 0.1, 0.03, 0.01]
iterations: 600
memory: 200
tolerance: 1.0e-10
al_rounds: 3
