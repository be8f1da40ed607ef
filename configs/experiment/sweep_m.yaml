# @package _global_
# Sweep the truncation order M (the paper's Figure 18) with the best preset:
#   python -m jaxpallet experiment=sweep_m                      (M = 3..600)
#   python -m jaxpallet experiment=sweep_m sweep.stop=100 sweep.step=5
#   python -m jaxpallet experiment=sweep_m hydra.run.dir=outputs/sweep   (rerun = resume)
# The paper's GA at every order, cold-started as in the paper:
#   python -m jaxpallet experiment=sweep_m search=ga_paper sweep.warm_start=false sweep.evolution_max_order=null
defaults:
  - override /search: hybrid

job: sweep
sweep:
  start: 3
  stop: 600
  step: 1
  warm_start: true           # start M from the optimum of the previous order (exact embedding)
  buckets: [8, 16, 32, 64, 128, 192, 256, 320, 400, 500, 600]   # one compiled program each
  evolution_max_order: 8     # CMA-ES (then L-BFGS) up to here; above, warm-started L-BFGS only
  evolution_restarts: 3      # CMA-ES seeds per order up to evolution_max_order (best kept)
  warm_refine:               # the refinement of warm-started orders
    optimizer: lbfgs
    sign_widths: [1.0, 0.25]
    abs_widths: [1.0, 0.25]
    iterations: 50
    tolerance: 1.0e-6
  samples_per_harmonic: 4    # optimisation grid: max(min_samples, 4 x bucket)
  min_samples: 500
  report_samples: 4800       # one report grid for every order (8 per half-period at M = 600)

hydra:
  run:
    dir: outputs/sweep/${search.name}/${now:%Y-%m-%d_%H-%M-%S}
