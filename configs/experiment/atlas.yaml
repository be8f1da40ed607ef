# @package _global_
# An atlas of solved moves for the online planner (jaxpallet.Planner): the default pallet's
# transfers, a grid over its volume and payloads 0-120 kg (configs/atlas/default.yaml),
# under the robot's default limits: the nodes of its searched lattice by the best preset and
# warm from a neighbour, the distinct answers kept; the nodes between filled from them.
# experiments/bench/atlas.py builds it the same way and prints what it cost.
#   python -m jaxpallet experiment=atlas
#   python -m jaxpallet experiment=atlas 'atlas.points=[1,1,1,4,3,3,4]' atlas.searched=null atlas.extra=null   # its lattice alone
#   python -m jaxpallet experiment=atlas hydra.run.dir=outputs/atlas   # rerun = resume
job: atlas
defaults:
  - override /search: best

hydra:
  run:
    dir: outputs/atlas/${now:%Y-%m-%d_%H-%M-%S}
