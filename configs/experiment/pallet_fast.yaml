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
  - /refine@planning.free_refine: pallet_first_free  # the first answer's moves without the cell
planning:
  refined: 1
  rounds: 0
  fresh: true
  improve: false
  doubt: null
  first: null     # (these settings are the first answer of experiment=pallet: no improvement after them)
