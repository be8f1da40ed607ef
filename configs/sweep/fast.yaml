# The fast sweep (with search=gradient): the gradient preset's full continuation (5 stages
# of L-BFGS) up to M = 8, each order warm-started from the last, then the short warm
# refinement of sweep=best above. About 6 minutes for M = 3..600 on 2 cores.
#   python -m jaxpallet experiment=sweep_m search=gradient sweep=fast
defaults:
  - best
  - _self_

evolution_max_order: 8       # the gradient preset's full schedule up to here
evolution_restarts: 1          # (one seed: the gradient search has no randomness)
cold_restart: true           # up to M = 8 also search from the 3-4-5 path, keep the better
