"""Radiation state-space fits of the committed paper-ship database at every stored speed.

    python benchmarks/hull_fits.py

Prints, per speed: memory states, worst relative A and B errors over the band, the largest pole
real part, passivity over the band, and the time to fit all speeds.
"""

import time

from flapfoil.models.hydrodynamic_database import default_database_path, load_database
from flapfoil.models.radiation_fit import fit_all_speeds


def main():
    db = load_database(default_database_path("paper_ship"))
    t0 = time.perf_counter()
    fits = fit_all_speeds(db)
    print(f"fitted {len(fits)} speeds in {time.perf_counter() - t0:.2f} s")
    print("| U [m/s] | memory states | max A error | max B error | max Re(pole) [rad/s] | passive over band |")
    print("|---|---|---|---|---|---|")
    for f in fits:
        r = f.report
        print(f"| {f.speed:.3f} | {r['states']} | {100 * max(map(max, r['added_mass_relative_error'])):.2f} % | "
              f"{100 * max(map(max, r['damping_relative_error'])):.2f} % | {r['max_pole_real_part']:.4f} | "
              f"{r['passive_over_band']} ({r['passivity_min_eig_relative']:+.1e} of max abs K) |")


if __name__ == "__main__":
    main()
