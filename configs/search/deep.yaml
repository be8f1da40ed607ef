# A continuation whose stages run to convergence: from the 3-4-5 path, smoothing widths
# 100 -> 0.01 in 12 geometric stages of 6000 L-BFGS steps (memory 200), on the presets'
# grid (max(300, 4 x M) midpoint cells). In the middle orders (M = 20-64) where a
# continuation ends depends on how far each stage converges, not only on its path: from
# the 3-4-5 path at M = 20 under the default limits 12 stages of 1500 steps end at
# 821.99 J, of 6000 at 815.74 J; at M = 25 816.71 against 813.11 J (on the 4800-sample
# report grid; experiments/results/sweep_full/probes/long_stages.py). It costs about a
# minute an order on a 2-core machine, so the sweep runs it only at its deep anchors
# (sweep.deep_anchors) and jaxpallet.optimize does not run it.
name: deep
strategy: none
init: poly345
min_samples: 300
samples_per_harmonic: 4
refine:
  sign_widths: &w12 [100.0, 43.2876, 18.7382, 8.1113, 3.5112, 1.5199, 0.6579, 0.2848, 0.1233, 0.0534, 0.0231, 0.01]
  abs_widths: *w12
  iterations: 6000
  memory: 200
  tolerance: 1.0e-10  # on |∇ merit|, merit = E / E0 (+ penalties): energy in units of the start's, per unit of z
  al_rounds: 3
