"""The Hull FMU's lateral modes (sway, roll, yaw): roll natural period, roll decay, head seas untouched."""

import math

import numpy as np
import pytest

from fmu_helpers import Unit
from flapfoil.fmus.build import build_fmu
from flapfoil.models import hull_time_domain as htd
from flapfoil.models.constants import KNOT
from flapfoil.models.lateral_hydrodynamics import default_lateral_database_path, load_lateral_database
from flapfoil.models.lateral_seakeeping import (lateral_raos, roll_mode, roll_natural_frequency,
                                                roll_period_formula)
from flapfoil.models.radiation_fit import fit_lateral
from flapfoil.models.waves import WaveComponents

U = 10.6 * KNOT


@pytest.fixture(scope="module")
def hull_fmu(tmp_path_factory):
    return build_fmu("hull", tmp_path_factory.mktemp("fmus"))


@pytest.fixture(scope="module")
def db():
    return load_lateral_database(default_lateral_database_path("paper_ship"))


def crossings(t, x):
    """Times of the upward zero crossings (linear interpolation between samples)."""
    i = np.flatnonzero((x[:-1] < 0) & (x[1:] >= 0))
    return t[i] - x[i] * (t[i + 1] - t[i]) / (x[i + 1] - x[i])


def test_roll_alone_is_in_quadrature_with_its_forcing_at_the_formulas_natural_period(db):
    # sway and yaw held by stiff springs (0.1 s): roll alone. At the natural frequency of
    # 2 pi sqrt((I44 + A44) / (rho g V GM)) the inertia and restoring cancel and the roll of the time-domain
    # model (the FMU's code: the fitted memory, exactly discretised) lags a sinusoidal roll moment by 90 deg
    fit = fit_lateral(db, 0.0).to_dict()
    bare = htd.CumminsModel(fit)
    springs = np.diag([bare.inertia()[0, 0], 0.0, bare.inertia()[2, 2]]) * (2 * math.pi / 0.1) ** 2
    model = htd.CumminsModel(fit, None, springs)
    calm = WaveComponents([1.0], [0.0], [0.0], [0.0], 20.0)
    dt, n = 0.05, 6000

    def phase(wf):
        hull = htd.TimeDomainHull(model, calm, np.zeros((1, 3)))
        hull.set_initial_state((0.0, 0.0, 0.0))
        roll = np.empty(n)
        for k in range(n):
            hull.step(k * dt, dt, (0.0, 1e5 * math.sin(wf * (k + 0.5) * dt), 0.0))
            roll[k] = hull.motions()[1]
        t = np.arange(1, n + 1) * dt
        keep = t > 150.0
        c = np.linalg.lstsq(np.column_stack([np.sin(wf * t[keep]), np.cos(wf * t[keep])]), roll[keep], rcond=None)[0]
        return math.atan2(c[1], c[0])

    w_formula = 2 * math.pi / roll_period_formula(db, roll_natural_frequency(db, 0.0, coupled=False), 0.0)
    # the quadrature frequency by one secant step from +-2 %
    lo, hi = 0.98 * w_formula, 1.02 * w_formula
    p_lo, p_hi = phase(lo), phase(hi)
    assert p_lo > -math.pi / 2 > p_hi
    w_quadrature = lo + (-math.pi / 2 - p_lo) * (hi - lo) / (p_hi - p_lo)
    assert abs(w_quadrature / w_formula - 1) < 0.02
    assert abs(phase(w_formula) + math.pi / 2) < 0.05


def test_free_ship_roll_decay_of_the_hull_fmu_has_the_coupled_natural_period_and_the_damping_put_in(hull_fmu, db):
    # the free ship (sway and yaw free) from a 0.1 rad heel in calm water at zero speed, with a user's linear
    # viscous roll damping: its period is the coupled model's 2 pi / w_n and its log decrement the fraction of
    # critical of the frequency-domain roll mode with that damping (wave radiation + the user's)
    b44 = 4.0e5
    u = Unit(hull_fmu)
    u.start(lateral_modes=1, sea_state_kind=0, initial_roll=0.1, speed=0.0, roll_damping_model=1,
            roll_damping_b44=b44)
    t, x = u.run(60.0, 0.05, names=("roll",))
    u.close()
    roll = x[:, 0]
    tc = crossings(t, roll)
    period = float(np.mean(np.diff(tc[:6])))
    assert abs(period * roll_natural_frequency(db, 0.0, coupled=True) / (2 * math.pi) - 1) < 0.02
    peaks = np.array([roll[(t > a) & (t < b)].max() for a, b in zip(tc[:5], tc[1:6])])
    delta = float(np.mean(np.log(peaks[:-1] / peaks[1:])))
    zeta = delta / math.hypot(2 * math.pi, delta)
    expected = roll_mode(db, 0.0, b44)[1]
    assert expected > 0.05
    assert abs(zeta / expected - 1) < 0.05


def test_lateral_modes_leave_heave_and_pitch_bit_for_bit_in_head_seas(hull_fmu):
    runs = []
    for lateral in (0, 1):
        u = Unit(hull_fmu)
        u.start(lateral_modes=lateral, speed=U, n_components=60)
        runs.append(u.run(60.0, 0.05, names=("heave", "pitch", "heave_acceleration", "wave_elevation"))[1])
        u.close()
    assert np.array_equal(runs[0], runs[1])
    assert np.std(runs[0][:, 0]) > 0.1


def test_oblique_regular_wave_roll_of_the_hull_fmu_is_the_frequency_domain_rao(hull_fmu, db):
    # a regular wave from 150 deg at 10.6 kn, away from the roll resonance, a linear viscous damping: the
    # time-domain roll amplitude is the frequency-domain RAO's. At speed the bare hull is directionally
    # unstable (the Munk moment, U^2 A22 in the yaw stiffness): the FMU's autopilot (yaw) and sway restoring
    # hold it, and the frequency-domain model gets the same terms
    b44 = 1.0e6
    omega, height = 0.6, 0.5
    damping, stiffness = htd.course_keeping(htd.CumminsModel(fit_lateral(db, U).to_dict()), 100.0, 20.0, 0.7)
    rao = lateral_raos(db, U, 150.0, [omega], viscous_roll_damping=b44, extra_damping=damping,
                       extra_stiffness=stiffness)
    u = Unit(hull_fmu)
    u.start(lateral_modes=1, sea_state_kind=3, speed=U, heading_deg=150.0, regular_wave_height=height,
            regular_wave_frequency=omega, roll_damping_model=1, roll_damping_b44=b44, sway_restoring_period=100.0,
            yaw_restoring_period=20.0)
    t, x = u.run(200.0, 0.05, names=("roll", "heave"))
    u.close()
    we = float(rao.encounter_omega.values[0])
    keep = t > 100.0
    tk = t[keep]
    m = np.column_stack([np.cos(we * tk), np.sin(we * tk), np.ones_like(tk), tk])
    c = np.linalg.lstsq(m, x[keep, 0], rcond=None)[0]
    amplitude = math.hypot(c[0], c[1])
    expected = abs(complex(rao["roll"].values[0])) * height / 2
    assert abs(amplitude / expected - 1) < 0.03


def test_the_two_plane_hull_steps_bit_for_bit_like_its_planes_apart_and_resumes_from_its_snapshot(db):
    """TwoPlaneHull (the Hull FMU's five modes) shares the wave grid and the state vector of the heave-pitch and
    sway-roll-yaw blocks: in an oblique irregular sea with forces on every mode and the quadratic roll damping,
    its motions are those of the two TimeDomainHulls stepped one after the other, bit for bit; restored from a
    snapshot mid-block (JSON round trip) into a new one, its own or one the Hull FMU wrote before it (a
    checkpoint of older code), it continues with the same numbers."""
    import json

    from flapfoil.models.hydrodynamic_database import default_database_path, load_database
    from flapfoil.models.radiation_fit import fit_hull
    from flapfoil.models.waves import SeaState

    vertical_db = load_database(default_database_path("paper_ship"))
    speed = vertical_db.speeds[np.argmin(np.abs(vertical_db.speeds - U))]
    vertical_model = htd.CumminsModel(fit_hull(vertical_db, speed).to_dict())
    lateral_fit = fit_lateral(db, speed).to_dict()
    held_damping, stiffness = htd.course_keeping(htd.CumminsModel(lateral_fit), 100.0, 20.0, 0.7)
    lateral_model = htd.CumminsModel(lateral_fit, held_damping + np.diag([0.0, 5.0e5, 0.0]), stiffness)
    sea = SeaState.from_parameters(hs=3.0, n_components=80, seed=3, heading_deg=150.0).components()
    excitation = np.random.default_rng(1).standard_normal((sea.omega.size, 5)) * 1e5 * (1 + 1j)

    def planes():
        v = htd.TimeDomainHull(vertical_model, sea, excitation[:, :2])
        v.set_initial(0.1, 0.01)
        lat = htd.TimeDomainHull(lateral_model, sea, excitation[:, 2:], np.array([0.0, 3.0e6, 0.0]))
        lat.set_initial_state((0.0, 0.05, 0.0))
        return v, lat

    def forces(k):
        return tuple(f * np.sin(0.3 * k + i) for i, f in enumerate((2e4, 1e5, 1e4, 5e4, 1e5)))

    n, dt = 700, 0.05  # past two blocks of 256 steps, through the ramp
    v, lat = planes()
    apart = []
    old_format = None  # the Hull FMU's state before TwoPlaneHull: the heave-pitch snapshot, the lateral one in it
    for k in range(n):
        f = forces(k)
        v.step(k * dt, dt, f[:2])
        lat.step(k * dt, dt, f[2:])
        apart.append(v.motions() + lat.motions() + [v.wave_elevation_now])
        if k == 400:
            old_format = json.loads(json.dumps({**v.snapshot(), "lateral": lat.snapshot()}))
    together = htd.TwoPlaneHull(*planes())
    joined = []
    snap = None
    for k in range(n):
        together.step(k * dt, dt, forces(k))
        joined.append(together.motions() + [together.wave_elevation_now])
        if k == 400:
            snap = json.loads(json.dumps(together.snapshot()))
    assert np.array_equal(np.array(apart), np.array(joined))
    assert np.std(np.array(joined)[:, 7]) > 0.01  # it rolls
    for saved in (snap, old_format):
        resumed = htd.TwoPlaneHull(*planes())
        resumed.restore(saved)
        again = []
        for k in range(401, n):
            resumed.step(k * dt, dt, forces(k))
            again.append(resumed.motions() + [resumed.wave_elevation_now])
        assert np.array_equal(np.array(again), np.array(joined[401:]))
