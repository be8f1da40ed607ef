# @package _global_
# One order per process, for Hydra multiruns with the joblib launcher (local processes).
# Each order starts cold from the 3-4-5 path, as in the paper's Figure 18:
#   python -m jaxpallet -m experiment=sweep_point 'trajectory.M=range(3,601)'
#   python -m jaxpallet -m experiment=sweep_point 'trajectory.M=range(3,601)' search=hybrid
# then gather the records:
#   python -m jaxpallet experiment=sweep_report 'sweep_report.paths=[multirun/sweep_point/ga_paper/<date_time>]'
defaults:
  - override /search: ga_paper
  - override /sweep: cold
  - override /hydra/launcher: joblib

job: sweep_point

hydra:
  launcher:
    n_jobs: 2                  # parallel local processes (this machine has 2 cores)
  sweep:
    dir: multirun/sweep_point/${search.name}/${now:%Y-%m-%d_%H-%M-%S}
    subdir: M${trajectory.M}
