# The paper's case with the real wing: NACA 0012 static curve with stall and Wagner lift.
extends: paper_ss5_10p6kn.yaml
name: paper_ss5_10p6kn_stall
description: As paper_ss5_10p6kn with the NACA 0012 lift curve (stall, drag) and unsteady (Wagner) lift
wing:
  lift_model: naca0012_static
  unsteady: true
