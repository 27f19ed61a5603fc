# Small waves, linear lift: the co-simulation should reproduce the coupled frequency-domain reference.
extends: paper_ss5_10p6kn.yaml
name: small_waves_linear
description: "Hs 0.5 m, Tp 11 s at 10.6 kn, linear lift, w = 0.5 (the linear regime)"
sea:
  hs: 0.5
