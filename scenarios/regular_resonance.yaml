# A regular head wave of 1 m height at the with-wing heave peak of the frequency-domain RAOs at 10.6 kn
# (lambda/L = 1.15: `flapfoil rao --wing --speeds-kn 10.6` prints it), where the wing cuts heave most:
# the paper's "significant reduction near resonance" (its Fig. 2c, d), co-simulated.
extends: paper_ss5_10p6kn.yaml
name: regular_resonance
description: Regular head wave H = 1 m at the with-wing heave peak (lambda/L = 1.15), 10.6 kn, with and without wing
sea:
  kind: regular
  height: 1.0
  wavelength_over_length: 1.15
simulation:
  duration: 400.0
