# The annual fuel map (docs/voyage.md, "The year"): the benefit map in fuel.  The paper's ship with its bow
# wing, its propeller and engine (sized for 10.6 kn in calm water) holding 8.61 kn (a database speed) in each
# of Bales' (1983) North Atlantic sea states (its mean Hs, most probable Tp) at two headings, each cell a
# record of 600 s after the ramp per seed with the run without the foil on the same waves; the cells'
# fuel rates weighted by their occurrence over 6000 hours at sea per year.  Cells the engine cannot hold and
# the heading the surge's added resistance does not cover (150 deg) are left out with their share.
# flapfoil sweep scenarios/sweep_year_fuel_map.yaml --workers 2 --out DIR
base: paper_ss5_constant_speed.yaml
name: year_fuel_map
year:
  basin: NorthAtlantic
  headings_deg: [180, 150]
  speed_kn: [8.6102]
  seeds: [1, 2]
  hours_at_sea_per_year: 6000
set:
  simulation.duration: 620
  output.plots: false
output: results/sweeps/year_fuel_map
