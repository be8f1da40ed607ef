# @package _global_
# The per-order multirun on a SLURM cluster with Hydra's submitit launcher: one job per
# order, cold-started (as experiment=sweep_point, but on a cluster). Needs the extra:
#   pip install -e '.[slurm]'
#   python -m jaxpallet -m experiment=sweep_slurm 'trajectory.M=range(3,601)' \
#       hydra.launcher.partition=<your partition> hydra.launcher.array_parallelism=64
# The same jobs as local processes through submitit (what the tests run):
#   python -m jaxpallet -m experiment=sweep_slurm hydra/launcher=submitit_local 'trajectory.M=3,4,5'
# Only settings that both submitit launchers know are set here; partition, account,
# qos and array_parallelism (the orders running at once, 256 by default) are SLURM's.
defaults:
  - override /search: ga_paper
  - override /sweep: cold
  - override /hydra/launcher: submitit_slurm

job: sweep_point

hydra:
  launcher:
    timeout_min: 30
    cpus_per_task: 4
    mem_gb: 8
    nodes: 1
    tasks_per_node: 1
  sweep:
    dir: multirun/sweep_slurm/${search.name}/${now:%Y-%m-%d_%H-%M-%S}
    subdir: M${trajectory.M}
