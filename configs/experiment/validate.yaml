# @package _global_
# Validate the model against measured motor torque and mechanical power (§2.4.2, Table 11):
#   python -m jaxpallet experiment=validate validate.data=<your.csv>
#   python -m jaxpallet experiment=validate \
#       'validate.trajectory={results: outputs/optimize/<date_time>, run: "M0=8 cma"}'
# CSV columns: time_s, torque_<joint>_Nm (motor side), power_<joint>_W for waist,
# shoulder, elbow.
job: validate
validate:
  data: experiments/data/synthetic_validation_345.csv       # relative to the working directory
  trajectory: poly345      # poly345, or {results: <optimize output folder>, run: <run name>}
  order: 10                # polynomial order of the smoothing fit (the paper fits polynomials)

hydra:
  run:
    dir: outputs/validate/${now:%Y-%m-%d_%H-%M-%S}
