# The paper's case with NACA 0012 section data at the wing's Reynolds number and Leishman-Beddoes dynamic stall.
extends: paper_ss5_10p6kn.yaml
name: paper_ss5_10p6kn_dynamic_stall
description: As paper_ss5_10p6kn with the NACA 0012 section at Re = U c_mac / nu, Wagner lift, added mass and Leishman-Beddoes dynamic stall
wing:
  lift_model: naca0012_dynamic_stall
  unsteady: true
