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
  return_atlas: default  # an atlas of the return moves; default: the packaged one (atlas/return.yaml); null: the atlas's answers run backwards
  refine: null    # the warm refinement (null: configs/refine/pallet.yaml)
  accept: 0.003   # the largest excess over the atlas's prediction a served answer may have (else: served again, then the full search)
  candidates: 6   # warm starts a move is served from (the atlas's, the nearest moves accepted, the 3-4-5 and 4-5-6-7 paths)
  refined: 2      # ... of them refined, the best by fitness first
  rounds: 1       # times the moves the rule rejects are served again from their neighbours' answers
  coarse: 150     # midpoint cells of the grid a move is refined on (measured and checked on the plan's grid and the dense grid)
  improve: true   # the moves the rule still rejects after the rounds: by the full search, one a core (the better answer kept)
  threads: null   # slices of the moves served side by side (null: the machine's cores, at most 4)
  chunk: 16       # warm: false: transfers per compiled program
  vmap: 1         # ... of them side by side under vmap (1: one after another, fastest on a CPU)
  free_reference: true  # also plan every move without the cell: the price of clearance
