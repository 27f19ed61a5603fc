# The vertical foil of vertical_foil_bow_quartering.yaml in beam seas: sea state 5 from 90 deg (from
# starboard), 10.6 kn; the same hull (five modes, Ikeda's roll damping, autopilot), foil and controller.
extends: vertical_foil_bow_quartering.yaml
name: vertical_foil_beam_sea
description: Paper's ship with a vertical foil under midship, 10.6 kn, Hs 5 m Tp 11 s from 90 deg (beam seas)
sea:
  heading_deg: 90.0
