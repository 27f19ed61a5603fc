# Two foils: the paper's wing under the bow (x = 15 m) and an identical one aft (x = -20 m), each with its
# own paper-law controller (w = 0.5, its own arm), their forces summed into the hull. A bow-stern pair
# rather than two half spans side by side: two half spans at the same x see the same motion and inflow,
# so without foil-foil interference (not modelled) they are one wing of lower aspect ratio; a wing aft
# moves with heave and pitch of the other sign and adds damping at the other end. The bow wing's wake
# reaching the aft wing (35 m, 35 chords, downstream) is neglected.
extends: paper_ss5_10p6kn.yaml
name: two_foils_10p6kn
description: Paper's ship with the paper's wing at x = 15 m and a second one at x = -20 m, 10.6 kn, Hs 5 m Tp 11 s
system:
  units:
    hull: {kind: hull}
    controller_bow: {kind: controller}
    wing_bow: {kind: wing}
    controller_aft: {kind: controller}
    wing_aft: {kind: wing, wing: {x_position: -20.0}}
  connections:
    - hull -> controller_bow          # heave, pitch and their rates (every hull output named like an input)
    - hull -> wing_bow                # the six motions
    - controller_bow -> wing_bow      # theta
    - wing_bow.heave_force -> hull.external_heave_force
    - wing_bow.pitch_moment -> hull.external_pitch_moment
    - hull -> controller_aft
    - hull -> wing_aft
    - controller_aft -> wing_aft
    - wing_aft.heave_force -> hull.external_heave_force     # summed with the bow wing's
    - wing_aft.pitch_moment -> hull.external_pitch_moment
