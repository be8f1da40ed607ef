# @package _global_
# Gather sweep records (sweep folders, multirun folders or sweep.jsonl files) into one
# table (series by preset and warm/cold starts) and one Figure 18:
#   python -m jaxpallet experiment=sweep_report 'sweep_report.paths=[outputs/sweep/hybrid/<date_time>,multirun/sweep_point/ga_paper/<date_time>]'
job: sweep_report
sweep_report:
  paths: []          # folders or files holding sweep.jsonl
  out: null          # where to write figure18.png and the tables (null: the first path's folder)

hydra:
  run:
    dir: outputs/sweep_report/${now:%Y-%m-%d_%H-%M-%S}
