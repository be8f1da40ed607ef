# @package _global_
# Identify one joint's Stribeck friction from steady-state runs (§2.2.2, eq 24-34):
#   python -m jaxpallet experiment=identify identify.joint=shoulder \
#       identify.data=experiments/data/synthetic_friction_shoulder.csv
# CSV columns: speed_deg_s and motor_torque_Nm (direct method, the waist), or speed_deg_s,
# torque_forward_Nm, torque_reverse_Nm (reciprocating method, shoulder and elbow).
job: identify
identify:
  joint: waist                                              # waist | shoulder | elbow
  data: experiments/data/synthetic_friction_waist.csv       # relative to the working directory

hydra:
  run:
    dir: outputs/identify/${identify.joint}/${now:%Y-%m-%d_%H-%M-%S}
