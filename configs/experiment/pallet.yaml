# @package _global_
# A whole pallet: every transfer of the pattern optimised under the robot's default limits
# (M = 8) and clear of the stack as it stands (cell/default: board, conveyor, the cases
# placed before, 5 cm margin), each warm-started from the nearest transfer planned before
# (or an atlas), the best preset as the fallback; moves.csv, pallet.json, pallet_top.png,
# pallet_layers.png, pallet_3d.png.
#   python -m jaxpallet experiment=pallet
#   python -m jaxpallet experiment=pallet planning.atlas=/path/to/atlas.npz
#   python -m jaxpallet experiment=pallet pallet.retime=energy_per_cycle_time
#   python -m jaxpallet experiment=pallet planning.warm=false planning.chunk=16   # every move by the full search, batched
job: pallet
defaults:
  - override /search: best
  - override /cell: default
trajectory:
  law: fourier
  M: 8
planning:
  warm: true      # from the nearest move planned before (or the atlas); false: the full search for every move
  atlas: default  # an atlas file (experiment=atlas) to start from; default: the packaged one (the default pallet); null: none
  refine: null    # the warm refinement (null: 4 stages, widths 0.3 -> 0.01, 300 steps)
  accept: 0.003   # the largest excess over the atlas's prediction before the full search runs
  chunk: 16       # warm: false: transfers per compiled program
  vmap: 1         # ... of them side by side under vmap (1: one after another, fastest on a CPU)
  free_reference: true  # also plan every move without the cell: the price of clearance
