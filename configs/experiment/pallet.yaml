# @package _global_
# A whole pallet: every transfer of the pattern optimised under the robot's default limits
# (M = 8, gradient), batched; moves.csv, pallet.json, pallet_top.png, pallet_layers.png.
#   python -m jaxpallet experiment=pallet
#   python -m jaxpallet experiment=pallet pallet.retime=energy_per_cycle_time
job: pallet
defaults:
  - override /search: gradient
trajectory:
  law: fourier
  M: 8
batch:
  chunk: 16     # transfers planned per compiled program (and saved together)
  vmap: 1       # of them side by side under vmap (1: one after another in the program, fastest on a CPU)
