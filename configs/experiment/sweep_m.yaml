# @package _global_
# Sweep the truncation order M (the paper's Figure 18): the gradient preset along the warm
# chain, the best preset at the anchors (sweep=anchored; the hybrid chain: search=hybrid sweep=best):
#   python -m jaxpallet experiment=sweep_m                      (M = 3..600)
#   python -m jaxpallet experiment=sweep_m sweep.stop=100 sweep.step=5
#   python -m jaxpallet experiment=sweep_m hydra.run.dir=outputs/sweep   (rerun = resume)
# The paper's GA at every order, cold-started as in the paper:
#   python -m jaxpallet experiment=sweep_m search=ga_paper sweep=cold
defaults:
  - override /search: gradient
  - override /sweep: anchored

job: sweep

# The gradient preset's refinement (memory 60, M = 3's search) in the program of 200 L-BFGS
# rows the sweep's other refinements run in: the same answers, one program a bucket.
search:
  refine:
    memory_capacity: 200

# Rank populations in float64: the orders with an evolutionary stage are small (M <= 8, and
# the best preset's CMA-ES member at M <= 4), where float32 saves little, and its rounding
# sent CMA-ES into higher basins at M = 5 and 6 (922.415 / 885.239 J against 921.557 /
# 881.881 J in float64, under the default limits).
evaluator:
  precision: float64

hydra:
  run:
    dir: outputs/sweep/${search.name}/${now:%Y-%m-%d_%H-%M-%S}
