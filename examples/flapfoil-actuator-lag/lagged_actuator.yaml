# The paper's case with the wing's pitch actuator as a first-order lag between the controller and the wing
# (the kind actuator_lag of this package): the controller's theta is the actuator's command.
extends: ../../scenarios/paper_ss5_10p6kn.yaml
name: lagged_actuator
description: Paper's ship, 10.6 kn, Hs 5 m Tp 11 s, the wing's pitch through a first-order actuator lag (tau 0.2 s)
system:
  units:
    hull: {kind: hull}
    controller: {kind: controller}
    actuator: {kind: actuator_lag, actuator_lag: {time_constant: 0.2}}
    wing: {kind: wing}
  connections:
    - hull -> controller                      # heave, pitch and their rates
    - controller.theta -> actuator.theta_command
    - actuator.theta -> wing.theta
    - hull -> wing                            # the six motions
    - wing.heave_force -> hull.external_heave_force
    - wing.pitch_moment -> hull.external_pitch_moment
