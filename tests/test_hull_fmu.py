"""Hull.fmu run by fmpy: compliance, RAOs, rollback, two FMUs in one process."""

import shutil
import zipfile

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu

from fmu_helpers import Unit, amplitude_at
from flapfoil.fmus.build import FMUS_DIR, MODELS_DIR, build_fmu
from flapfoil.models.constants import GRAVITY, KNOT
from flapfoil.models.hydrodynamic_database import default_database_path, load_database
from flapfoil.models.seakeeping import response_amplitude_operators

U = 10.6 * KNOT  # Fn 0.25 for the 50 m ship
L = 50.0


@pytest.fixture(scope="module")
def hull_fmu(tmp_path_factory):
    return build_fmu("hull", tmp_path_factory.mktemp("fmus"))


def test_hull_fmu_passes_fmpy_validation_and_declares_units(hull_fmu):
    assert validate_fmu(str(hull_fmu)) == []
    md = read_model_description(str(hull_fmu))
    units = {v.name: v.unit for v in md.modelVariables}
    assert units["heave"] == "m" and units["pitch"] == "rad" and units["external_heave_force"] == "N"
    assert units["external_pitch_moment"] == "N.m" and units["heave_velocity"] == "m/s"
    assert all(v.description for v in md.modelVariables)
    assert md.coSimulation.needsExecutionTool is False or md.coSimulation.needsExecutionTool == "false" \
        or not md.coSimulation.needsExecutionTool
    assert md.coSimulation.canGetAndSetFMUstate
    with zipfile.ZipFile(hull_fmu) as z:
        names = z.namelist()
    # embedded code lives under a content-hashed package; nothing is called plain "models"
    assert not any(n.startswith("resources/models/") for n in names)
    assert any(n.startswith("resources/flapfoil_hull_") and n.endswith("/hull_time_domain.py") for n in names)


def test_regular_wave_raos_match_the_frequency_domain_within_two_percent_of_peak(hull_fmu):
    db = load_database(default_database_path("paper_ship"))
    speed = db.speeds[np.argmin(np.abs(db.speeds - U))]
    lam = np.array([0.5, 0.75, 1.0, 1.1, 1.25, 1.5, 2.0, 3.0])
    omega = np.sqrt(2 * np.pi * GRAVITY / (lam * L))
    fd = response_amplitude_operators(db, speed, db.omega)  # at the database frequencies: no interpolation
    heave_fd = np.interp(omega, db.omega, np.abs(fd.heave.values))
    pitch_fd = np.interp(omega, db.omega, np.abs(fd.pitch.values))
    heave_peak, pitch_peak = np.abs(fd.heave.values).max(), np.abs(fd.pitch.values).max()
    # compare against the FD model evaluated at exactly the same frequencies
    fd_exact = response_amplitude_operators(db, speed, omega)
    unit = Unit(hull_fmu)
    try:
        for k, w in enumerate(omega):
            we = w + w**2 / GRAVITY * speed
            te = 2 * np.pi / we
            if k:
                unit.slave.reset()
            unit.start(speed=speed, sea_state_kind=3, regular_wave_height=2.0, regular_wave_frequency=w,
                       ramp_duration=20.0)
            dt = te / 40
            t, x = unit.run(20.0 + 60 * te, dt)
            sel = t > t[-1] - 20 * te
            heave = amplitude_at(t[sel], x[sel, 0], we)
            pitch = amplitude_at(t[sel], x[sel, 1], we)
            assert abs(heave - abs(fd_exact.heave.values[k])) < 0.02 * heave_peak, (lam[k], heave, heave_fd[k])
            assert abs(pitch - abs(fd_exact.pitch.values[k])) < 0.02 * pitch_peak, (lam[k], pitch, pitch_fd[k])
    finally:
        unit.close()


def test_rollback_with_fmu_state_repeats_steps_bit_for_bit(hull_fmu):
    unit = Unit(hull_fmu)
    try:
        unit.start(speed=U, sea_state_kind=1, significant_wave_height=5.0, peak_period=11.0, seed=3)
        unit.run(30.0, 0.05)
        state = unit.slave.getFMUstate()
        _, first = unit.run(31.0, 0.05, names=("heave", "pitch", "heave_velocity", "wave_elevation"), t0=30.0)
        unit.slave.setFMUstate(state)
        _, again = unit.run(31.0, 0.05, names=("heave", "pitch", "heave_velocity", "wave_elevation"), t0=30.0)
        assert np.array_equal(first, again)
        # serialised state too
        blob = unit.slave.serializeFMUstate(state)
        unit.run(35.0, 0.05, t0=31.0)
        unit.slave.setFMUstate(unit.slave.deSerializeFMUstate(blob))
        _, third = unit.run(31.0, 0.05, names=("heave", "pitch", "heave_velocity", "wave_elevation"), t0=30.0)
        assert np.array_equal(first, third)
        unit.slave.freeFMUstate(state)
    finally:
        unit.close()


def run_side_by_side(fmu_a, fmu_b, params_a, params_b, t_end):
    """Two instances in this one process, stepped alternately; their (heave, pitch) histories."""
    a, b = Unit(fmu_a, "a"), Unit(fmu_b, "b")
    try:
        a.start(**params_a)
        b.start(**params_b)
        out_a, out_b = [], []
        for k in range(int(round(t_end / 0.05))):
            for unit, out in ((a, out_a), (b, out_b)):
                unit.slave.doStep(k * 0.05, 0.05)
                out.append(unit.get("heave", "pitch"))
        return np.array(out_a), np.array(out_b)
    finally:
        a.close()
        b.close()


def test_two_hull_fmus_with_different_parameters_run_side_by_side(hull_fmu):
    wave = dict(speed=U, sea_state_kind=3, regular_wave_frequency=1.0)
    xa, xb = run_side_by_side(hull_fmu, hull_fmu, dict(wave, regular_wave_height=1.0),
                              dict(wave, regular_wave_height=3.0), 150.0)
    np.testing.assert_allclose(xb, 3.0 * xa, rtol=1e-9, atol=1e-12)


def test_an_fmu_built_from_other_code_runs_its_own_code_in_the_same_process(hull_fmu, tmp_path):
    # a copy of the sources whose excitation is doubled: a different content hash, a different package
    models, fmus = tmp_path / "models", tmp_path / "fmus"
    shutil.copytree(MODELS_DIR, models, ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copytree(FMUS_DIR, fmus, ignore=shutil.ignore_patterns("__pycache__"))
    src = (models / "hull_time_domain.py").read_text()
    marker = 'self.excitation = np.array(fit["excitation_re"], dtype=float) + 1j * np.array(fit["excitation_im"], dtype=float)'
    assert marker in src
    (models / "hull_time_domain.py").write_text(src.replace(marker, marker + "\n        self.excitation = self.excitation * 2.0"))
    other = build_fmu("hull", tmp_path / "other", models_dir=models, fmus_dir=fmus)
    wave = dict(speed=U, sea_state_kind=3, regular_wave_height=1.0, regular_wave_frequency=0.9)
    new, old = run_side_by_side(hull_fmu, other, wave, wave, 120.0)
    np.testing.assert_allclose(old, 2.0 * new, rtol=1e-9, atol=1e-12)


def test_hull_fmu_runs_where_flapfoil_is_not_importable(hull_fmu, tmp_path):
    # a child interpreter that sees numpy and fmpy (site-packages added by hand, .pth files not run)
    # but neither flapfoil nor scipy-dependent project code
    import subprocess
    import sys
    import sysconfig

    site = sysconfig.get_paths()["purelib"]
    script = f"""
import sys
sys.path.append({site!r})
try:
    import flapfoil
    raise SystemExit("flapfoil importable")
except ImportError:
    pass
from fmpy import simulate_fmu
res = simulate_fmu({str(hull_fmu)!r}, stop_time=60.0, step_size=0.05, output=['heave', 'pitch'],
                   start_values={{'sea_state_kind': 3, 'regular_wave_height': 2.0, 'regular_wave_frequency': 0.9}})
assert 'flapfoil' not in sys.modules and 'scipy' not in sys.modules and 'capytaine' not in sys.modules
assert not any(m == 'models' or m.startswith('models.') for m in sys.modules)
print(max(abs(res['heave'])))
"""
    out = subprocess.run([sys.executable, "-S", "-c", script], capture_output=True, text=True, timeout=120,
                         cwd=tmp_path)
    assert out.returncode == 0, out.stderr[-2000:]
    assert 0.5 < float(out.stdout.strip().splitlines()[-1]) < 5.0


def test_hull_fit_command_writes_fit_and_figure(tmp_path, capsys):
    from flapfoil.orchestrator.cli import main
    import json

    assert main(["hull", "fit", "--speed-kn", "10.6", "--out", str(tmp_path)]) == 0
    payload = json.loads((tmp_path / "paper_ship_fit_10.6kn.json").read_text())
    assert payload["fits"][0]["report"]["max_pole_real_part"] < 0
    assert (tmp_path / "paper_ship_fit_10.6kn.png").stat().st_size > 10_000
    assert main(["hull", "fit", "--speed-kn", "16", "--out", str(tmp_path / "bad")]) == 2  # above the database's
    assert "expected 0 to 15.07 kn" in capsys.readouterr().err
    assert not (tmp_path / "bad").exists()
