# The sweep of experiment=sweep_m: sweep=fast, with the warm chain's refinement near the
# exact model (widths 0.05 -> 0.01: at sweep=fast's 1.0 -> 0.25 the embedded optimum is not a
# minimum of the smoothed model, the iterate moves away and the exact check keeps the start),
# and more effort at the anchor orders (every order up to M = 32, where the curve falls
# fastest: limits off the chain between the table's orders 20, 25 and 32 stayed up to 0.15%
# above jaxpallet.optimize alone (M = 23, 27: the orders above carry the one below and a
# truncation down does not reach it); above it the orders the best-known table holds,
# jaxpallet/best_known.csv, and M = 256):
# up to M = 52 the best preset (jaxpallet.optimize's search, its member chosen by the true M)
# from the 3-4-5 path beside the warm chain, and a longer refinement of the warm start
# (5 stages, widths 5 -> 0.01, 400 steps) at every anchor; above M = 52 that refinement also
# from the M = 40 answer embedded (as the best preset's from_order_40); the best answer is
# kept. At the deep anchors (M = 20, 25, 32, 40, 50, 64) the deep preset also runs from the
# 3-4-5 path (12 stages of 6000 steps: where the middle orders' continuations end depends on
# how far each stage converges; about a minute an order); at the evolution anchor M = 10
# CMA-ES (cma_long, one seed) on the order's own 1000 samples. Then the pass down: from each
# anchor towards the one below, every order refined from the answer of the order above
# truncated to it (fitted on the move: fourier.truncate; 3 stages, widths 0.25 -> 0.01,
# 150 steps) until two orders in a row gain nothing. Then the polish: every anchor up to
# M = 64 refined once more at widths 0.01 -> 0.001 (anchor_polish; the searches end at 0.01),
# kept where lower: after the chain and the pass down, so it only lowers. Above
# M = 128 the chain and the pass down search an order every 2.5% of M (and the anchors); the
# orders between take the searched order below's answer, embedded exactly. Last, an order
# above the one below it carries that one up, so the reported curve cannot rise.
defaults:
  - fast
  - /search@anchor_search: best
  - /search@deep_search: deep
  - /search@evolution_search: cma_long
  - _self_

anchors: [3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20, 21, 22, 23, 24, 25, 26, 27, 28, 29, 30, 31, 32, 40, 50, 64, 80, 100, 128, 200, 256, 400, 600]
anchor_max_order: 52
deep_anchors: [20, 25, 32, 40, 50, 64]   # also the deep preset (stages run to convergence) from the 3-4-5 path
evolution_anchors: [10]  # also CMA-ES (cma_long) from the 3-4-5 path on the order's 1000 samples: M = 10's basin
evolution_anchor_restarts: 1  # its seeds (seeds 0 and 1 both reach that basin; the sweep ran 3 before, about 90 core-s more)
anchor_base: 40
anchor_refine:
  optimizer: lbfgs
  sign_widths: [5.0, 1.0, 0.2, 0.05, 0.01]
  abs_widths: [5.0, 1.0, 0.2, 0.05, 0.01]
  iterations: 400
  memory: 200
  tolerance: 1.0e-10  # on |∇ merit|, merit = E / E0 (+ penalties): energy in units of the start's, per unit of z
anchor_polish:     # after the pass down, each anchor's answer up to polish_max_order refined at narrower widths
  optimizer: lbfgs  # (the searches end at 0.01, where the smoothed minimum is 0.01-0.03% above the exact one)
  sign_widths: [0.01, 0.003, 0.001]
  abs_widths: [0.01, 0.003, 0.001]
  iterations: 400
  memory: 200
  tolerance: 1.0e-10
polish_max_order: 64
warm_refine:
  optimizer: lbfgs
  sign_widths: [0.05, 0.01]
  abs_widths: [0.05, 0.01]
  iterations: 50
  memory_capacity: 200  # its memory (10) in the anchors' program of 200 rows: the same answers, one compile a bucket
  tolerance: 1.0e-6  # on |∇ merit|, merit = E / E0 (+ penalties): energy in units of the start's, per unit of z
descend: true
descend_misses: 2
descend_refine:
  optimizer: lbfgs
  sign_widths: [0.25, 0.05, 0.01]
  abs_widths: [0.25, 0.05, 0.01]
  iterations: 150
  memory: 200
  tolerance: 1.0e-10
  al_rounds: 3
thin_above: 128              # above it, an order every 2.5% of M (and the anchors) is searched and walked down;
thin_spacing: 0.025          # the orders between carry the one below (the curve falls ~0.004% an order at M = 200)
buckets: [8, 16, 32, 64, 128, 256, 400, 600]
