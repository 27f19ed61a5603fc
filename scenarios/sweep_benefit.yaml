# The benefit map of the paper's ship and wing: effective power saving over the North Atlantic sea states
# of Bales (1983) -- Hs at each state's mean, Tp at each state's most probable value (so the grid holds the
# seven states SS2-SS8 themselves, for the annual mean) -- at the paper's two speeds.
# 7 x 6 x 2 = 84 cases of 600 s each (statistics after the 20 s ramp); step 0.025 s for the short
# encounter periods of Tp 7.5 s at 12.9 kn.  See docs/hull_pipeline.md, "The benefit map".
base: paper_ss5_10p6kn.yaml
name: sweep_benefit
mode: cartesian
axes:
  sea.hs: [0.3, 0.88, 1.88, 3.25, 5.0, 7.5, 11.5]
  sea.tp: [7.5, 8.8, 9.7, 12.4, 15.0, 16.4]
  ship.speed_kn: [10.6, 12.9]
set:
  simulation.duration: 600
  simulation.step: 0.025
  simulation.compare_without_wing: false
  output.plots: false
output: results/sweeps/sweep_benefit
