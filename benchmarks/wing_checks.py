"""Wing figures: Wagner-state lift against Theodorsen, and the towing-tank table.

    python benchmarks/wing_checks.py
"""

import numpy as np

from flapfoil.models.tank import plunge_lift_phasor, theodorsen_plunge_lift
from flapfoil.models.wing import FlappingWing, WingGeometry


def main():
    wing = FlappingWing(WingGeometry(), 0.0, 7.0, 2.0, (0.0, 0.0), "linear", unsteady=True)
    print("harmonic plunge, paper wing, U = 2 m/s: lift amplitude and phase vs Theodorsen")
    print("    k   |L| error   phase error [rad]")
    for k in (0.05, 0.1, 0.2, 0.3, 0.5, 0.75, 1.0):
        m, h0, w = plunge_lift_phasor(wing, k)
        e = theodorsen_plunge_lift(wing, k, h0, w)
        print(f"  {k:4.2f}  {100 * (abs(m) / abs(e) - 1):+6.2f} %   {np.angle(m) - np.angle(e):+.4f}")


if __name__ == "__main__":
    main()
