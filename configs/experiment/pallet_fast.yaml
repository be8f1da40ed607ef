# @package _global_
# experiment=pallet's first answer alone, with no improvement after it (about a minute warm on
# a 2-core machine): each move refines only its best warm start (the moves without the cell
# with half the steps), no second round, and what the warm-start rule rejects is served by
# the fresh continuation from the polynomial paths (configs/refine/pallet_fresh.yaml)
# instead of the full search. The same settings as experiment=pallet's planning.first, the
# same fingerprint: either reads the other's moves back. The price: on the default pattern
# 50 of 80 transfers end higher than experiment=pallet's improved answer (the pallet's total
# +0.03%); every transfer within +0.6% of the same move planned alone by optimize
# (docs/guide/pallet.md).
#   python -m jaxpallet experiment=pallet_fast
defaults:
  - pallet
planning:
  refined: 1
  rounds: 0
  free_refine: {sign_widths: [0.3, 0.1, 0.03, 0.01], abs_widths: [0.3, 0.1, 0.03, 0.01], iterations: 150, memory: 60, tolerance: 1.0e-10, al_rounds: 3}
  fresh: true
  improve: false
  doubt: null
  first: null     # (these settings are the first answer of experiment=pallet: no improvement after them)
