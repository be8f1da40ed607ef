# CMA-ES long, then a continuation: the recipe that found the best-known M = 10 answers
# (experiments/bench/best_known.py: population 100, up to 1000 generations, sigma0 0.15,
# then 10 geometric stages of widths 1 -> 0.01, 3000 L-BFGS steps each). At M = 10 the
# lowest basin known (840.588 J on 4800 samples, both limits settings) is one that no
# continuation from the 3-4-5 path reaches, and this search reaches it on the sweep's own
# grid (1000 samples; on the best preset's 300 it ends 0.42% higher): seeds 0 and 1 alike,
# about 22 s of one core once compiled (experiments/results/sweep_full/probes/). The sweep
# runs it at its evolution anchors (sweep.evolution_anchors); jaxpallet.optimize does not.
name: cma_long
strategy: auto_cma
init: poly345
population_size: 100
max_generations: 1000
stall_generations: 300
function_tolerance: 1.0e-7
init_std: 0.15               # sigma0, in scaled decision units
progress_every: 0
refine:
  sign_widths: &w10 [1.0, 0.599484, 0.359381, 0.215443, 0.129155, 0.077426, 0.046416, 0.027826, 0.016681, 0.01]
  abs_widths: *w10
  iterations: 3000
  memory: 200
  tolerance: 1.0e-10  # on |∇ merit|, merit = E / E0 (+ penalties): energy in units of the start's, per unit of z
  al_rounds: 3
