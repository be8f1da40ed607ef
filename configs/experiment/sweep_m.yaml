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

hydra:
  run:
    dir: outputs/sweep/${search.name}/${now:%Y-%m-%d_%H-%M-%S}
