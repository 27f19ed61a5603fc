# The paper's case read with the paper's own equations (docs/paper_case.md):
# eq. 1-3 give the angle of attack alpha = (1 - w) atan(dh/dt / U) from the wing's heave velocity alone,
#   - the inflow angle is the hull motion's (the incident orbital velocity is not in it): wing.inflow
#   - the self-pitch theta = w atan(dh/dt / U) is the wing's angle to the horizon (ship pitch does not
#     enter alpha): controller.angle_reference absolute (the controller adds the hull's pitch)
# eq. 20's first form, T = L sin(theta + alpha): lift normal to the relative inflow (the default).
# Everything else as paper_ss5_10p6kn (linear lift without drag, JONSWAP Hs 5 m Tp 11 s gamma 3.3, seed 1).
extends: paper_ss5_10p6kn.yaml
name: paper_assumptions_10p6kn
description: The paper's reading of its eq. 1-3 (no orbital velocity in phi, absolute self-pitch), 10.6 kn
wing:
  inflow: hull_motion
  lift_normal_to: inflow
controller:
  angle_reference: absolute
