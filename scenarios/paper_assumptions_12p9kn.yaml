# The paper's assumption set (paper_assumptions_10p6kn.yaml) at the paper's second speed, 12.9 kn.
extends: paper_assumptions_10p6kn.yaml
name: paper_assumptions_12p9kn
description: The paper's reading of its eq. 1-3 (no orbital velocity in phi, absolute self-pitch), 12.9 kn
ship:
  speed_kn: 12.9
