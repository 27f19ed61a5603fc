# SYNTHETIC example voyage, not a real one: the paper's ship with its bow wing, its propeller and engine
# (sized for 10.6 kn in calm water) holding 8.61 kn (a database speed) on a synthetic westbound route in head
# seas: 12 legs of 6 h, each one of Bales' (1983) North Atlantic sea states 2-5 (mean Hs up to 3.25 m, their
# occurrences renormalised), drawn by `python -m flapfoil.models.voyage` (the route file's header says how).
# Each of the 4 distinct sea states runs once per seed, a record of 600 s after the ramp standing for its 6-hour
# legs (taken as statistically steady), with the run without the foil on the same waves (docs/voyage.md).
# flapfoil voyage scenarios/example_voyage.yaml --workers 2 --out DIR
name: example_voyage
description: SYNTHETIC example voyage (not a real one) - Bales' North Atlantic sea states 2-5 in head seas, the paper's ship at 8.61 kn
scenario: paper_ss5_constant_speed.yaml
route: example_voyage_moderate_route.csv
record_s: 600
seeds: [1, 2]
set:
  output.plots: false
output: results/voyages/example_voyage
