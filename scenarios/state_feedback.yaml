# The second controller law: LQR state feedback on heave, pitch and their rates (the wing as a
# motion-damping fin), gains designed with python-control at run time from the weights below.
extends: paper_ss5_10p6kn.yaml
name: state_feedback
description: Paper's case with the LQR state-feedback pitch law instead of the feathering law
controller:
  law: state_feedback
  motion_weight: [1.0, 100.0]
  theta_weight: 1.0
  theta_max_deg: 20.0
  theta_rate_max_deg: 60.0
