# The second controller law: LQR state feedback on heave, pitch and their rates (the wing as an active
# motion-damping fin), gains designed with python-control at run time from the weights below. This law
# drives the wing to large angles, so the scenario uses the real wing (NACA 0012 curve with stall, Wagner
# lift) rather than the paper's linear lift, which would give unbounded forces.
extends: paper_ss5_10p6kn.yaml
name: state_feedback
description: Paper's case with the LQR state-feedback pitch law, NACA 0012 lift with stall, unsteady lift
wing:
  lift_model: naca0012_static
  unsteady: true
controller:
  law: state_feedback
  motion_weight: [1.0, 100.0]
  theta_weight: 10.0
  theta_max_deg: 20.0
  theta_rate_max_deg: 60.0
