extends: paper_ss5_12p9kn.yaml
name: paper_ss5_12p9kn_no_wing
description: Paper's ship without the wing, 12.9 kn, Hs 5 m Tp 11 s, 3 hours
wing:
  enabled: false
