# The paper's second arrangement: a vertical foil under the hull (the paper's wing geometry, span vertical,
# centre 6.0 m below the waterline at midship: root 0.2 m below the keel), driven by the ship's sway, roll
# and yaw, its pitch from the thrust law on its transverse motion (w = 0.5) plus an anti-roll term on the
# roll rate. Sea state 5 from 150 deg (bow quartering, from starboard), 10.6 kn. No bow wing.
# The hull runs its five modes (ship.lateral); at speed the bare hull is directionally unstable (the Munk
# moment), so an idealised autopilot holds yaw (20 s, 0.7 of critical) and sway is held softly (100 s).
extends: paper_ss5_10p6kn.yaml
name: vertical_foil_bow_quartering
description: Paper's ship with a vertical foil under midship, 10.6 kn, Hs 5 m Tp 11 s from 150 deg
ship:
  lateral: true
  roll_damping: ikeda
sea:
  heading_deg: 150.0
system:
  units:
    hull: {kind: hull}
    foil_controller: {kind: foil_controller, controller: {law: anti_roll, feathering: 0.5, k_roll_rate: 0.5}}
    # unit names that are not prefixes of one another: fmpy's SSP runner matches a parameter set's
    # names 'unit.variable' to a unit by prefix, without the dot ('foil' would take 'foil_controller.*')
    vertical_foil: {kind: vertical_foil, wing: {dihedral_deg: 90.0, x_position: 0.0, y_position: 0.0, depth: 6.0}}
  connections:
    - hull -> foil_controller         # roll, sway, roll and yaw rates (every hull output named like an input)
    - hull -> vertical_foil           # the five modes, their rates and accelerations
    - foil_controller -> vertical_foil  # theta
    - vertical_foil.sway_force -> hull.external_sway_force
    - vertical_foil.heave_force -> hull.external_heave_force
    - vertical_foil.roll_moment -> hull.external_roll_moment
    - vertical_foil.pitch_moment -> hull.external_pitch_moment
    - vertical_foil.yaw_moment -> hull.external_yaw_moment
