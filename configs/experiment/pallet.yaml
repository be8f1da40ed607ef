# @package _global_
# A whole pallet: every transfer of the pattern optimised under the robot's default limits
# (M = 8) and clear of the stack as it stands (cell/default: board, conveyor, the cases
# placed before, 5 cm margin), each served from warm starts (the same move without the
# cell, the atlas, the nearest transfers planned before). First a first answer (planning.first:
# one refined start a move, what the warm-start rule rejects served by a fresh continuation,
# no full search), written; then, in a process of its own (planning.background), the
# improvement: every move served again with the settings below, the fresh continuation for
# answers far below the atlas's prediction (planning.doubt), the full search for what the
# rule rejects, each move keeping the better of its two answers, the files written
# again (experiment=pallet_fast: the first answer alone); moves.csv, pallet.json,
# pallet_top.png, pallet_layers.png, pallet_3d.png.
#   python -m jaxpallet experiment=pallet
#   python -m jaxpallet experiment=pallet planning.atlas=/path/to/atlas.npz
#   python -m jaxpallet experiment=pallet pallet.retime=energy_per_cycle_time
#   python -m jaxpallet experiment=pallet planning.warm=false planning.chunk=16   # every move by the full search, batched
#   python -m jaxpallet experiment=pallet planning.background=false   # the improvement in the command, after the first answer
#   python -m jaxpallet experiment=pallet planning.first=null         # no first answer: the settings below alone
job: pallet
defaults:
  - /refine@planning.first.free_refine: pallet_first_free  # the first answer's moves without the cell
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
  free_refine: null  # ... of the moves planned without the cell, the price of clearance (null: refine)
  accept: 0.003   # the largest excess over the atlas's prediction (with the cell: over the move's answer without it) a served answer may have (else: served again)
  candidates: 6   # warm starts a move is served from (the atlas's, the nearest moves accepted, the 3-4-5 and 4-5-6-7 paths)
  refined: 2      # ... of them refined, the best by fitness first
  rounds: 1       # times the moves the rule rejects are served again from their neighbours' answers (configs/refine/pallet_rescue.yaml)
  coarse: 150     # midpoint cells of the grid a move is refined on (measured and checked on the plan's grid and the dense grid)
  fresh: false    # the moves the rule still rejects after the rounds: a fresh continuation from the polynomial paths (configs/refine/pallet_fresh.yaml), side by side (the better answer kept; on in experiment=pallet_fast)
  fresh_samples: 300  # ... on this many midpoint cells
  fresh_refined: 1    # ... from the better of the two paths (2: from both)
  doubt: 0.005    # an accepted answer more than this below the atlas's prediction is also served afresh (the atlas does not know the move, its starts' basins are suspect), the better kept; null: never
  improve: true   # then the moves the rule still rejects: by the full search (what optimize runs), one a core (the better answer kept)
  first:          # the first answer, written before the improvement (null: none): ...
    refined: 1    # ... one refined start a move
    rounds: 0     # ... no second round
    fresh: true   # ... what the rule rejects by the fresh continuation, side by side (never the full search)
    doubt: null   # ... no answer doubted
    # free_refine: the moves without the cell with half the steps (configs/refine/pallet_first_free.yaml, in the defaults above)
  background: true  # the improvement in a process of its own, after the command has written the first answer (output/background/: log, status); false: in the command
  threads: null   # moves served side by side, one a thread (null: the machine's cores, at most 4)
  chunk: 16       # warm: false: transfers per compiled program
  vmap: 1         # ... of them side by side under vmap (1: one after another, fastest on a CPU)
  free_reference: true  # also plan every move without the cell: the price of clearance
