# The paper's second speed: 12.9 kn (Fn 0.30), same sea and wing.
extends: paper_ss5_10p6kn.yaml
name: paper_ss5_12p9kn
description: Paper's ship and wing, 12.9 kn, head seas Hs 5 m Tp 11 s, w = 0.5, linear lift, 3 hours
ship:
  speed_kn: 12.9
