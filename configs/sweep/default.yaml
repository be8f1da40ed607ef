# The sweep over M (experiment=sweep_m, sweep_point, sweep_slurm): the orders, the grids,
# and a plain chain (every order runs the configured search, warm-started from the last).
start: 3
stop: 600
step: 1
warm_start: true             # start M from the optimum of the previous order (exact embedding)
buckets: [8, 16, 32, 64, 128, 192, 256, 320, 400, 500, 600]   # one compiled program each
evolution_max_order: null    # the search's evolutionary stage up to here; above, refinement only (null: everywhere)
evolution_restarts: 1        # seeds of the evolutionary stage per order (best kept)
cold_restart: false          # up to evolution_max_order also search warm orders from the 3-4-5 path
cold_strategy: null          # with cold_restart, also run this evolutionary strategy (e.g. auto_cma) from the 3-4-5 path
warm_refine: null            # the refinement of warm-started orders (null: the search's own)
descend: false               # after the chain, the pass down from each anchor (and the top) and the carry up
descend_misses: 2            # the pass down leaves a segment after this many orders in a row that gain nothing
descend_refine: null         # the pass down's refinement of a truncated answer (null: warm_refine, else the search's)
thin_above: null             # above this order search only every thin_spacing x M (and the anchors); the rest carry (null: every order)
thin_spacing: 0.025          # with thin_above: the least spacing of two searched orders, a fraction of M
samples_per_harmonic: 4      # optimisation grid: max(min_samples, 4 x bucket)
min_samples: 500
report_samples: 4800         # one report grid for every order (8 per half-period at M = 600)
