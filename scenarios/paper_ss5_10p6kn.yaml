# The paper's case (Belibassakis 2015): the 50 m ship at 10.6 kn (Fn 0.25) in head seas,
# JONSWAP Hs = 5 m, Tp = 11 s, with the bow wing under the paper's pitch law w = 0.5.
name: paper_ss5_10p6kn
description: Paper's ship and wing, 10.6 kn, head seas Hs 5 m Tp 11 s, w = 0.5, linear lift, 3 hours
ship:
  hull: paper_ship
  speed_kn: 10.6
sea:
  kind: irregular
  spectrum: jonswap
  hs: 5.0
  tp: 11.0
  gamma: 3.3
  components: 200
  seed: 1
  ramp: 20.0
wing:
  enabled: true
  span: 6.0
  root_chord: 1.0
  tip_chord: 0.5
  sweep_deg: 9.4
  pivot_fraction: 0.3333333333333333
  x_position: 15.0
  depth: 7.0
  lift_model: linear
controller:
  law: paper
  feathering: 0.5
simulation:
  duration: 10800.0
  step: 0.05
  output_interval: 0.5
  algorithm: gauss-seidel
