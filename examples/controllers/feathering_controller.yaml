# The paper's law as a pythonfmu FMU (feathering_controller.py, from docs/interoperability.md), for
#   pythonfmu build -f feathering_controller.py
#   flapfoil controller test feathering_controller.yaml --battery quick
# The inputs keep their role names (heave_velocity, pitch_velocity, speed): only the parameters are set.
name: feathering_controller
controller:
  fmu:
    path: FeatheringController.fmu
    parameters: {w: 0.5, arm: 15.264213845468159}   # arm = x_w - x_r of the paper's ship
