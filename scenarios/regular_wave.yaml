# A regular head wave of 1 m height and lambda/L = 1.25 (near the heave resonance of encounter).
extends: paper_ss5_10p6kn.yaml
name: regular_wave
description: Regular head wave H = 1 m, lambda/L = 1.25, 10.6 kn, with wing
sea:
  kind: regular
  height: 1.0
  wavelength_over_length: 1.25
simulation:
  duration: 600.0
