# The quick battery: one of each kind of case, short runs, for a first look and for CI (under 3 minutes on
# 2 cores with the paper law alongside: docs/controller_testing.md).  Every controller runs the same cases.
name: quick
description: 7 regular head waves across the heave-pitch resonance, Bales SS3-SS7 at both speeds (one seed), one oblique sea
# the paper's ship and wing (scenarios/paper_ss5_10p6kn.yaml); the sea and speed come from each case
base:
  ship: {hull: paper_ship, speed_kn: 10.6}
  sea:
    kind: irregular
    spectrum: jonswap
    gamma: 3.3
    components: 200
    ramp: 20.0
    # components up to 3.5 x the peak frequency (they hold all but 0.54 % of a JONSWAP sea's variance): the
    # 0.05 s step then resolves the shortest encounter period of SS3 (Tp 7.5 s) at 12.9 kn
    omega_max_factor: 3.5
  wing: {enabled: true, span: 6.0, root_chord: 1.0, tip_chord: 0.5, sweep_deg: 9.4,
         pivot_fraction: 0.3333333333333333, x_position: 15.0, depth: 7.0}
  # recorded every step: the time at the rate limit of a controller FMU is counted from the record
  simulation: {step: 0.05, output_interval: 0.05, algorithm: gauss-seidel, compare_without_wing: true}
# the wing model the bench trusts: NACA 0012 at the wing's Reynolds number, Leishman-Beddoes dynamic stall
wing: {lift_model: naca0012_dynamic_stall, unsteady: true}
# oblique seas: the controller drives the vertical foil under midship (scenarios/vertical_foil_bow_quartering.yaml)
vertical_foil:
  units:
    hull: {kind: hull}
    # the VerticalFoil FMU has the NACA 0012 curve with static stall, not dynamic stall
    vertical_foil: {kind: vertical_foil, wing: {dihedral_deg: 90.0, x_position: 0.0, y_position: 0.0, depth: 6.0,
                                                lift_model: naca0012_static, unsteady: false}}
  connections:
    - hull -> foil_controller
    - hull -> vertical_foil
    - foil_controller -> vertical_foil
    - vertical_foil.sway_force -> hull.external_sway_force
    - vertical_foil.heave_force -> hull.external_heave_force
    - vertical_foil.roll_moment -> hull.external_roll_moment
    - vertical_foil.pitch_moment -> hull.external_pitch_moment
    - vertical_foil.yaw_moment -> hull.external_yaw_moment
groups:
  # the with-wing heave peak is met at 1.63 rad/s at 10.6 kn (lambda/L = 1.15, docs/paper_case.md)
  - {name: regular, kind: regular, height: 1.0, speeds_kn: [10.6], duration: 120,
     encounter_frequencies: [1.0, 1.25, 1.45, 1.63, 1.8, 2.1, 2.6]}
  - {name: irregular, kind: irregular, sea_states: [3, 4, 5, 6, 7], speeds_kn: [10.6, 12.9], seeds: [1],
     duration: 200}
  - {name: oblique, kind: oblique, sea_states: [5], headings_deg: [150.0], speeds_kn: [10.6], seeds: [1],
     duration: 200}
# the robustness variants on one case (a variant case is judged like its nominal one: against the paper law on
# the same waves)
variants_on: [{group: irregular, sea_states: [5], speeds_kn: [10.6], seeds: [1]}]
variants:
  noisy_delayed_sensor:
    sensor: {noise_std: {heave_velocity: 0.05, pitch_velocity: 0.005}, delay_steps: 2, seed: 1}
  slow_actuator:
    actuator: {theta_max_deg: 15.0, theta_rate_max_deg: 30.0}
criteria:
  thrust_ratio_min: 0.9
  limits_fraction_max: 0.05
  stall_fraction_max: 0.1
