"""Physical constants and the one sign convention of flapfoil.

Axes are ship-fixed and translate with the mean forward speed U: x forward,
y to port, z up, origin on the calm waterline at midship.  Heave xi3 is
positive up; pitch xi5 is right-handed about y, so positive pitch is bow
down: a point at x moves vertically by ``vertical_displacement(x)``.
Head seas travel toward -x (wave heading 180 deg).  Complex amplitudes in
flapfoil use the e^{+i w t} convention; Capytaine's e^{-i w t} results are
converted once, in :mod:`hydrodynamic_database`.

numpy only: embedded in the FMUs.
"""

GRAVITY = 9.81  # m/s^2, the value Capytaine uses by default
RHO_SEA_WATER = 1025.0  # kg/m^3
RHO_FRESH_WATER = 1000.0  # kg/m^3
KINEMATIC_VISCOSITY_SEA_WATER = 1.19e-6  # m^2/s at 15 degC (ITTC 7.5-02-01-03)
KINEMATIC_VISCOSITY_FRESH_WATER = 1.0034e-6  # m^2/s at 20 degC (ITTC 7.5-02-01-03), a towing tank
KNOT = 1852.0 / 3600.0  # m/s
KILOPOND = 9.80665  # N per kp (the paper quotes thrust in kp)

# The paper's case, for the FMUs' start values (a unit run by another master without parameters set
# runs the paper's case): 10.6 kn, and the rotation centre of the committed paper_ship database
# (its attributes rotation_centre_x_m, rotation_centre_z_m; a test checks they agree), the wing at x = 15 m.
PAPER_SPEED = 10.6 * KNOT  # m/s
PAPER_ROTATION_CENTRE = (-0.264213845468159, -0.9999999999999998)  # m
PAPER_WING_X = 15.0  # m


def vertical_displacement(heave, pitch, x, x_rotation_centre=0.0):
    """Vertical displacement [m] of a hull point at longitudinal position x.

    z(x) = xi3 - (x - x_r) xi5 ; positive pitch is bow down.
    """
    return heave - (x - x_rotation_centre) * pitch


def froude_number(speed, length):
    """Length Froude number U / sqrt(g L)."""
    return speed / (GRAVITY * length) ** 0.5


def speed_from_froude(froude, length):
    return froude * (GRAVITY * length) ** 0.5
