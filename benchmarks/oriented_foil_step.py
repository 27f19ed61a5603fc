"""Per-step cost of the foil at any orientation against the bow wing's own per-step path.

The vertical foil (models/oriented_foil.py) maps the hull's five-mode motion onto the wing's section model and
adds the side force and the roll and yaw moments; this prints what that costs per call, interleaved with the
bow wing's FlappingWing.forces in the same process (the machine may be loaded: compare the two, not the
absolute figures), and the transverse wave probe against the vertical one.
"""

import math
import time

from flapfoil.models.oriented_foil import HullMotion, OrientedFoil
from flapfoil.models.waves import SeaState
from flapfoil.models.wing import FlappingWing, WingGeometry, WingKinematics

U = 10.6 * 1852 / 3600
N = 20000


def timed(fn, n=N):
    t = time.perf_counter()
    for i in range(n):
        fn(i)
    return (time.perf_counter() - t) / n * 1e6


def main():
    for lift_model, unsteady in (("linear", False), ("naca0012_static", True)):
        wing = FlappingWing(WingGeometry(), 15.0, 7.0, U, (-0.264, -1.0), lift_model, unsteady=unsteady)
        foil = OrientedFoil(position=(0.0, 0.0, -6.0), dihedral_deg=90.0, speed=U, rotation_centre=(-0.264, -1.0),
                            lift_model=lift_model, unsteady=unsteady)

        def bow(i):
            s = math.sin(0.01 * i)
            wing.forces(WingKinematics(0.5 * s, 0.01 * s, 0.6 * s, 0.01 * s, 0.05 * s, incident_vertical_velocity=0.3 * s))

        def vertical(i):
            s = math.sin(0.01 * i)
            foil.forces(HullMotion((0.5 * s, 0.0, 0.05 * s, 0.0, 0.01 * s), (0.6 * s, 0.0, 0.06 * s, 0.0, 0.01 * s)),
                        0.05 * s, incident_velocity=(0.3 * s, 0.1 * s))

        runs = {"bow wing": [], "vertical foil": []}
        for _ in range(3):
            runs["bow wing"].append(timed(bow))
            runs["vertical foil"].append(timed(vertical))
        b, v = min(runs["bow wing"]), min(runs["vertical foil"])
        print(f"{lift_model}{' + Wagner' if unsteady else ''}: bow wing forces {b:.2f} us, vertical foil forces "
              f"{v:.2f} us per call (best of 3 interleaved runs of {N}); ratio {v / b:.2f}")
    sea = SeaState.from_parameters(hs=5.0, tp=11.0, heading_deg=150.0).components()
    probe = sea.probe(0.0, -6.0, U)
    h = 0.05
    w = timed(lambda i: probe.vertical_velocity(i * h, h))
    v = timed(lambda i: probe.transverse_velocity(i * h, h))
    print(f"wave probe, 200 components, on the step grid: vertical velocity {w:.2f} us, transverse {v:.2f} us per step")


if __name__ == "__main__":
    main()
