# theta = k v_w on the wing's vertical velocity (proportional_controller.py), for
#   pythonfmu build -f proportional_controller.py
#   flapfoil controller test proportional_controller.yaml --battery quick
name: proportional_controller
controller:
  fmu:
    path: ProportionalController.fmu
    variables: {theta: theta, wing_vertical_velocity: wing_vertical_velocity}
    parameters: {k: 0.06}
