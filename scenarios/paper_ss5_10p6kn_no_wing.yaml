# The bare hull in the paper's sea at 10.6 kn.
extends: paper_ss5_10p6kn.yaml
name: paper_ss5_10p6kn_no_wing
description: Paper's ship without the wing, 10.6 kn, Hs 5 m Tp 11 s, 3 hours
wing:
  enabled: false
