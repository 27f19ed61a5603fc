"""Hull FMU figures: RAO agreement with the frequency-domain model, and microseconds per doStep.

    python benchmarks/hull_fmu.py [--out DIR]

Builds Hull.fmu, drives it with fmpy in regular head waves at 10.6 kn (Fn 0.25) for
lambda/L from 0.5 to 3, and prints |xi| from the FMU against the frequency-domain
RAO (errors relative to the RAO peak), then times doStep in a 3-hour irregular sea.
"""

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

from flapfoil.fmus.build import build_fmu
from flapfoil.models.constants import GRAVITY, KNOT
from flapfoil.models.hydrodynamic_database import default_database_path, load_database
from flapfoil.models.seakeeping import response_amplitude_operators


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", default=None)
    args = p.parse_args(argv)
    out = Path(args.out or tempfile.mkdtemp(prefix="flapfoil_bench_"))
    t0 = time.perf_counter()
    fmu = build_fmu("hull", out)
    print(f"built {fmu} in {time.perf_counter() - t0:.1f} s")
    md = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    slave = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(fmu)), modelIdentifier="Hull", instanceName="h")
    slave.instantiate()
    db = load_database(default_database_path("paper_ship"))
    speed = db.speeds[np.argmin(np.abs(db.speeds - 10.6 * KNOT))]
    lam = np.array([0.5, 0.75, 1.0, 1.1, 1.25, 1.5, 2.0, 2.5, 3.0])
    omega = np.sqrt(2 * np.pi * GRAVITY / (lam * 50.0))
    fd = response_amplitude_operators(db, speed, omega)
    peaks = np.abs(response_amplitude_operators(db, speed).heave.values).max(), \
        np.abs(response_amplitude_operators(db, speed).pitch.values).max()
    print(f"RAO check at U = {speed:.4f} m/s (Fn 0.25), regular waves H = 2 m, 60 encounter periods, last 20 fitted")
    print(" lambda/L  heave FMU  heave FD  err/peak   pitch/k FMU  pitch/k FD  err/peak")
    worst = [0.0, 0.0]
    for k, w in enumerate(omega):
        we = w + w**2 / GRAVITY * speed
        te = 2 * np.pi / we
        if k:
            slave.reset()
        slave.setupExperiment(startTime=0.0)
        slave.enterInitializationMode()
        slave.setReal([vr["speed"], vr["regular_wave_height"], vr["regular_wave_frequency"]], [speed, 2.0, w])
        slave.setInteger([vr["sea_state_kind"]], [3])
        slave.exitInitializationMode()
        dt = te / 40
        n = int(round((20 + 60 * te) / dt))
        x = np.zeros((n, 2))
        for i in range(n):
            slave.doStep(i * dt, dt)
            x[i] = slave.getReal([vr["heave"], vr["pitch"]])
        t = (np.arange(n) + 1) * dt
        sel = t > t[-1] - 20 * te
        m = np.column_stack([np.cos(we * t[sel]), np.sin(we * t[sel]), np.ones(sel.sum())])
        amp = [np.hypot(*np.linalg.lstsq(m, x[sel, j], rcond=None)[0][:2]) for j in range(2)]
        h_fd, p_fd = abs(fd.heave.values[k]), abs(fd.pitch.values[k])
        kk = w**2 / GRAVITY
        eh, ep = (amp[0] - h_fd) / peaks[0], (amp[1] - p_fd) / peaks[1]
        worst = [max(worst[0], abs(eh)), max(worst[1], abs(ep))]
        print(f" {lam[k]:7.2f}  {amp[0]:9.4f}  {h_fd:8.4f}  {100 * eh:+6.2f} %   {amp[1] / kk:10.4f}  {p_fd / kk:10.4f}  {100 * ep:+6.2f} %")
    print(f"worst |error| / peak: heave {100 * worst[0]:.2f} %, pitch {100 * worst[1]:.2f} %")

    # timing: 3 hours of the paper's sea at the default step
    slave.reset()
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    slave.setReal([vr["speed"]], [speed])
    slave.setInteger([vr["sea_state_kind"]], [1])
    slave.exitInitializationMode()
    dt, n = 0.05, int(3 * 3600 / 0.05)
    ins = [vr["external_heave_force"], vr["external_pitch_moment"]]
    outs = [vr["heave"], vr["pitch"], vr["heave_velocity"], vr["pitch_velocity"], vr["wave_elevation"]]
    t0 = time.perf_counter()
    for i in range(n):
        slave.setReal(ins, [0.0, 0.0])
        slave.doStep(i * dt, dt)
        slave.getReal(outs)
    wall = time.perf_counter() - t0
    print(f"3 h at dt = {dt} s ({n} steps, 200 wave components): {wall:.1f} s wall, "
          f"{1e6 * wall / n:.1f} us per step (setReal + doStep + getReal), {3 * 3600 / wall:.0f} x real time")
    slave.terminate()
    slave.freeInstance()
    return 0


if __name__ == "__main__":
    sys.exit(main())
