# The paper's case with the ship's own propulsion at constant ship speed: the propeller and engine of
# paper_ss5_constant_power.yaml (sized for the calm-water resistance at 10.6 kn), a speed controller holding
# the speed through the governor; the power the sea and the foil ask for (docs/propulsion.md).  In the
# paper's sea (Hs 5 m) the engine cannot hold 10.6 kn without the foil (the added resistance is above the
# calm-water resistance, the engine's margins 15 % and 10 %), so the speed held is the database's 6.46 kn
# (3.322085 m/s), where the hull, the wing and the added resistance are linear about the speed held.
extends: paper_ss5_10p6kn.yaml
name: paper_ss5_constant_speed
description: Paper's ship and wing, Hs 5 m Tp 11 s, propeller and engine sized at 10.6 kn holding 6.46 kn, 3 hours
ship:
  speed_kn: 6.4576
propulsion:
  mode: constant_speed
  design_speed_kn: 10.6
  ship_speed_kn: 6.4576
