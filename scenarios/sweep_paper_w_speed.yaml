# The paper's ship and wing: feathering w from 0 (rigid) to 1 (feathered) at the database speeds
# between 8 and 14 kn, three sea realisations each (45 cases; 3 hours each).
base: paper_ss5_10p6kn.yaml
name: sweep_paper_w_speed
mode: cartesian
axes:
  controller.feathering: {start: 0.0, stop: 1.0, num: 5}
  ship.speed_kn: [8.61, 10.6, 12.9]
  sea.seed: [1, 2, 3]
set:
  simulation.compare_without_wing: false
output: results/sweeps/sweep_paper_w_speed
