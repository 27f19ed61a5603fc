# The paper's case with the ship's own propulsion at constant power: a B-series propeller and a geared
# engine sized for the hull's calm-water resistance at 10.6 kn (models/operating_point.size_propulsion), the
# brake power of that calm-water point held; the speed the sea and the foil leave (docs/propulsion.md).
extends: paper_ss5_10p6kn.yaml
name: paper_ss5_constant_power
description: Paper's ship and wing, Hs 5 m Tp 11 s, propeller and engine at the calm-water 10.6 kn brake power, 3 hours
propulsion:
  mode: constant_power
  design_speed_kn: 10.6
