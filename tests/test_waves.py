import math

import numpy as np
import pytest

from flapfoil.models.waves import (RegularWave, SeaState, WaveComponents, WaveSpectrum, encounter_frequency,
                                   wave_frequency_from_encounter)


@pytest.mark.parametrize("kind,gamma", [("jonswap", 3.3), ("jonswap", 1.0), ("jonswap", 7.0), ("pierson-moskowitz", 1.0)])
def test_hs_is_exact_on_the_discrete_grid(kind, gamma):
    sea = SeaState.from_parameters(kind, hs=5.0, tp=11.0, gamma=gamma, n_components=150, seed=3)
    c = sea.components()
    assert 4 * math.sqrt(c.spectral_moment(0)) == pytest.approx(5.0, abs=1e-6)


def test_continuous_spectrum_is_normalised_and_peaks_at_tp():
    s = WaveSpectrum("jonswap", 3.0, 9.0, 3.3)
    w = np.linspace(0.05, 15, 200001)
    S = s.density(w)
    assert 4 * math.sqrt(np.trapezoid(S, w)) == pytest.approx(3.0, rel=1e-4)
    assert w[np.argmax(S)] == pytest.approx(2 * math.pi / 9.0, rel=1e-3)


def test_jonswap_gamma_one_is_pierson_moskowitz():
    w = np.linspace(0.2, 3, 50)
    a = WaveSpectrum("jonswap", 5, 11, 1.0).density(w)
    b = WaveSpectrum("pierson-moskowitz", 5, 11).density(w)
    np.testing.assert_allclose(a, b, rtol=1e-12)
    # Bretschneider closed form: S = 5/16 Hs^2 wp^4 w^-5 exp(-5/4 (wp/w)^4), normalised on a finite band
    wp = 2 * math.pi / 11
    closed = 5 / 16 * 25 * wp**4 * w**-5 * np.exp(-1.25 * (wp / w) ** 4)
    np.testing.assert_allclose(b, closed, rtol=2e-3)


def test_three_hour_variance_matches_m0():
    t = np.arange(0.0, 3 * 3600.0, 0.5)
    ratios = []
    for seed in (1, 2, 3, 4):
        c = SeaState.from_parameters(hs=5.0, tp=11.0, n_components=200, seed=seed, ramp_duration=0.0).components()
        eta = c.elevation(t, x=0.0, speed=5.45)
        ratios.append(np.var(eta) / c.spectral_moment(0))
    assert np.mean(ratios) == pytest.approx(1.0, abs=0.05)


def test_realisation_does_not_repeat_within_three_hours():
    sea = SeaState.from_parameters(hs=5.0, tp=11.0, n_components=200, seed=5, ramp_duration=0.0)
    c = sea.components()
    assert c.repeat_period() == math.inf
    # A grid of multiples of dw repeats after 2 pi / dw (half an hour here); the jittered one does not.
    dw = c.delta_omega[0]
    multiples = (np.floor(c.omega[0] / dw) + np.arange(len(c))) * dw
    grid = WaveComponents(multiples, c.amplitude, c.phase, c.delta_omega)
    period = grid.repeat_period()
    assert period == pytest.approx(2 * math.pi / dw) and period < 3 * 3600
    t = np.arange(0.0, 1800.0, 0.5)
    for comps, expect_repeat in ((grid, True), (c, False)):
        a, b = comps.elevation(t), comps.elevation(t + period)
        corr = np.corrcoef(a, b)[0, 1]
        assert (corr > 0.999) if expect_repeat else (abs(corr) < 0.5), corr


def test_orbital_velocity_is_earth_frame_time_derivative_times_exp_kz():
    U, z, X = 5.45, -7.0, 12.0
    c = SeaState.from_parameters(hs=2.0, tp=8.0, n_components=40, seed=9, ramp_duration=0.0).components()
    h = 1e-4
    for t in (3.0, 47.5, 200.0):
        # earth-fixed point X is at ship-fixed x = X - U t
        def eta_earth(tt):
            return float(c.elevation(tt, x=X - U * tt, speed=U))
        detadt_each = []
        for i in range(len(c)):
            single = WaveComponents(c.omega[i:i + 1], c.amplitude[i:i + 1], c.phase[i:i + 1], c.delta_omega[i:i + 1])
            d = (float(single.elevation(t + h, X - U * (t + h), U)) - float(single.elevation(t - h, X - U * (t - h), U))) / (2 * h)
            detadt_each.append(d * math.exp(c.wavenumber[i] * z))
        w = float(c.vertical_velocity(t, x=X - U * t, z=z, speed=U))
        assert w == pytest.approx(sum(detadt_each), rel=1e-6, abs=1e-9)
        # at the surface the velocity is the plain earth-frame derivative
        d0 = (eta_earth(t + h) - eta_earth(t - h)) / (2 * h)
        assert float(c.vertical_velocity(t, x=X - U * t, z=0.0, speed=U)) == pytest.approx(d0, rel=1e-6)


def test_seed_determines_the_realisation():
    a = SeaState.from_parameters(seed=11).components()
    b = SeaState.from_parameters(seed=11).components()
    d = SeaState.from_parameters(seed=12).components()
    np.testing.assert_array_equal(a.omega, b.omega)
    np.testing.assert_array_equal(a.phase, b.phase)
    np.testing.assert_array_equal(a.amplitude, b.amplitude)
    assert not np.allclose(a.phase, d.phase)
    assert not np.allclose(a.omega, d.omega)


def test_encounter_frequency_round_trip_and_head_sea_sign():
    w = np.linspace(0.2, 3, 30)
    we = encounter_frequency(w, 6.0)
    assert np.all(we > w)
    np.testing.assert_allclose(wave_frequency_from_encounter(we, 6.0), w, rtol=1e-12)


def test_regular_wave_and_ramp():
    wave = RegularWave.from_wavelength(2.0, 100.0, ramp_duration=10.0)
    assert wave.wavelength == pytest.approx(100.0)
    c = wave.components()
    assert float(c.ramp(0.0)) == 0.0 and float(c.ramp(5.0)) == pytest.approx(0.5) and float(c.ramp(11.0)) == 1.0
    t = np.linspace(20, 60, 4001)
    assert np.max(np.abs(c.elevation(t, speed=3.0))) == pytest.approx(1.0, rel=1e-3)


@pytest.mark.parametrize("kwargs,field", [({"hs": -1.0}, "significant_wave_height"), ({"tp": 0.0}, "peak_period"),
                                          ({"gamma": 20.0}, "gamma"), ({"spectrum": "bretschneider2"}, "spectrum"),
                                          ({"n_components": 0}, "n_components"), ({"seed": -3}, "seed")])
def test_bad_sea_parameters_name_the_field(kwargs, field):
    with pytest.raises(ValueError, match=field):
        SeaState.from_parameters(**kwargs)


def test_wave_probe_is_the_same_sum_as_the_components():
    c = SeaState.from_parameters(hs=3.0, tp=9.0, n_components=60, seed=4, ramp_duration=15.0).components()
    probe = c.probe(x=15.0, z=-7.0, speed=5.45)
    for t in (3.0, 14.9, 40.0, 1234.5):
        eta, w = probe.values(t)
        assert eta == pytest.approx(float(c.elevation(t, x=15.0, speed=5.45)), rel=1e-12, abs=1e-14)
        assert w == pytest.approx(float(c.vertical_velocity(t, x=15.0, z=-7.0, speed=5.45)), rel=1e-12, abs=1e-14)


def test_wave_probe_velocity_only_equals_the_pair():
    c = SeaState.from_parameters(hs=2.0, tp=8.0, n_components=40, seed=2).components()
    probe = c.probe(x=10.0, z=-5.0, speed=4.0)
    for t in (1.0, 33.3):
        assert probe.vertical_velocity(t) == probe.values(t)[1]


def test_wave_sums_on_the_step_grid_equal_the_direct_sum_for_hours():
    """Block evaluation on t = k h agrees with the direct sum to rounding, across block edges and after
    three hours (nothing accumulates), and ramps like the realisation."""
    c = SeaState.from_parameters(hs=5.0, tp=11.0, n_components=200, seed=1, ramp_duration=20.0).components()
    probe = c.probe(x=15.0, z=-7.0, speed=5.45)
    h = 0.05
    sums = probe._w_sums
    for k in (0, 1, 17, 255, 256, 257, 400, 216000 - 1, 216000):
        on_grid = probe.vertical_velocity(k * h, h)
        direct = float(c.vertical_velocity(k * h, x=15.0, z=-7.0, speed=5.45))
        assert on_grid == pytest.approx(direct, rel=1e-11, abs=1e-13), k
        block, m = sums.on_grid(k * h, h)
        assert block[m + 1, 0] == pytest.approx(float(sums.at((k + 1) * h)[0]), rel=1e-11, abs=1e-13)
    # a master counting in integer nanoseconds: time and step off by a few ulps are the same grid
    t = 600 * h * (1 + 3e-16)
    assert probe.vertical_velocity(t, h * (1 - 2e-16)) == probe.vertical_velocity(600 * h, h)
    t_end = 10800.0
    jittered = (t_end + h) - t_end  # a step as the difference of two large times: 0.05 + 1.8e-12
    assert jittered != h and sums.grid_step(jittered) == h
    assert sums.grid_step(h + 2e-9) == h + 2e-9  # a step that really differs makes a new grid
    # off the grid: the direct sum
    assert probe.vertical_velocity(600 * h + 0.01, h) == float(sums.at(600 * h + 0.01)[0])


def test_wave_sums_on_the_grid_depend_only_on_the_step_index():
    """What makes FMU state restore bit for bit without saving any of it: a fresh evaluator asked for
    step k mid-block gives exactly what a long-running one gave."""
    c = SeaState.from_parameters(hs=3.0, tp=9.0, n_components=80, seed=5).components()
    running = c.probe(x=10.0, z=-5.0, speed=4.0)
    h = 0.04
    sequence = [running.vertical_velocity(k * h, h) for k in range(0, 700)]
    fresh = c.probe(x=10.0, z=-5.0, speed=4.0)
    assert [fresh.vertical_velocity(k * h, h) for k in range(333, 700)] == sequence[333:]
