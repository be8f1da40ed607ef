# Root config of the jaxpallet app (`python -m jaxpallet`, `jaxpallet`).
# Groups: robot/, task/, trajectory/, experiment/. An experiment file lists only what it
# changes (`# @package _global_`). Override anything on the command line, e.g.
#   python -m jaxpallet task=paper samples=2000
defaults:
  - robot: md1200yj
  - task: paper
  - trajectory: poly345
  - _self_
  - optional experiment: null

job: evaluate          # evaluate | calibrate
samples: 1000          # midpoint-rule cells over [t0, tf] for energy integrals
seed: 0

hydra:
  run:
    dir: outputs/${job}/${now:%Y-%m-%d_%H-%M-%S}
  sweep:
    dir: multirun/${job}/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra.job.num}
  job:
    chdir: false
