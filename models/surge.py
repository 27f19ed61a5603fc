"""The ship's speed as a state: surge under propeller, foil, calm-water and wave resistance.

    (m + A11) du/dt = (1 - t) T_prop + sum T_foil - R_calm(u) - R_waves(t)

* R_calm(u): Holtrop-Mennen (calm_water_resistance.holtrop_mennen) on the ship's form;
* R_waves(t) = the mean added resistance plus its slow variation, by Newman's approximation (Newman 1974,
  "Second-order, slowly-varying forces on vessels in irregular waves", Proc. Int. Symp. Dynamics of Marine
  Vehicles and Structures in Waves, London): with T_ii = R_aw(w_i) / zeta_a^2 the mean drift coefficient
  of component i (any of the balance's added-resistance methods) and T_ij ~ (T_ii + T_jj) / 2,

      R_waves(t) = Re sum_i sum_j a_i a_j T_ij exp(i (phi_i - phi_j)) = Re(A_T(t) conj(A(t))),
      A(t) = sum_i c_i exp(i w_e,i t),  A_T(t) = sum_i T_ii c_i exp(i w_e,i t),

  c_i the components' complex amplitudes (waves.WaveComponents): the double sum at the difference
  frequencies in O(n) per step, its mean sum_i a_i^2 T_ii the balance's mean added resistance exactly;
* A11: the hydrodynamic database holds heave and pitch only (models/data/paper_ship_hydrodynamics.nc), so
  A11 is estimated by Söding's (1982) formula as given by Fossen (2011, Handbook of Marine Craft
  Hydrodynamics and Motion Control, sec. 6.4), A11 = 2.7 rho V^(5/3) / L^2 (about 7 % of m for the paper's
  ship; the usual 5-10 %), or given.

The step is exponential: over a step h with the forces held, R_calm linearised at the step's start,
u(t + h) = u_eq + (u - u_eq) exp(-R' h / M), u_eq = u + (F - R(u)) / R', M = m + A11 — exact for a
resistance linear in u (the test checks it), second-order accurate for Holtrop-Mennen's, and stable at any
step (a forward-Euler step is not once h > 2 M / R').

numpy only (the surge FMU embeds it).
"""

from __future__ import annotations

import bisect
import math

import numpy as np

from .constants import RHO_SEA_WATER


def soding_surge_added_mass(displacement_volume, length, rho=RHO_SEA_WATER):
    """A11 = 2.7 rho V^(5/3) / L^2 [kg] (Söding 1982, via Fossen 2011)."""
    for name, v in (("displacement_volume", displacement_volume), ("length", length), ("rho", rho)):
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
            raise ValueError(f"{name} = {v!r}: expected a finite number > 0")
    return 2.7 * rho * displacement_volume ** (5.0 / 3.0) / length**2


def surge_added_mass(database, displacement_volume, length, rho=RHO_SEA_WATER):
    """(A11 [kg], where it came from): the database's surge added mass at its lowest frequency and zero speed
    when it holds surge (slow surge sees the low-frequency limit), else Söding's estimate.  ``database``: an
    xarray Dataset in flapfoil's layout (hydrodynamic_database), or None."""
    if database is not None and "Surge" in list(database.coords.get("radiating_dof", [])):
        a = database["added_mass"]
        if "forward_speed" in a.dims:
            a = a.isel(forward_speed=0)
        value = float(a.sel(radiating_dof="Surge", influenced_dof="Surge").isel(omega=0))
        return value, "the hydrodynamic database's surge added mass at its lowest frequency"
    return (soding_surge_added_mass(displacement_volume, length, rho),
            "Söding (1982) as given by Fossen (2011): 2.7 rho V^(5/3) / L^2 (the database holds no surge)")


def holtrop_mennen_resistance(particulars, version="1984", step=0.005):
    """R_calm(u) [N] as a function of speed [m/s]: Holtrop-Mennen tabulated every ``step`` m/s up to the
    method's limit Fn = 0.4 (its ``max_speed``) and interpolated linearly (the formula is smooth: the
    interpolation's error, R'' h^2 / 8, is below 1e-5 of R above 1 m/s at the default step, 5e-4 at
    0.1-0.5 m/s; three evaluations of the formula per surge step would be the surge unit's main cost).  Below 0.1 m/s linear to zero at rest (the
    method's Reynolds number is undefined at rest, and a ship there has no resistance to speak of); astern
    (u < 0, the sea's drift force above the thrust) -R(-u), the hull's resistance the same either way (an
    approximation: a ship's resistance astern is of that order, not zero, which would let it run away)."""
    from .calm_water_resistance import holtrop_mennen
    from .constants import GRAVITY

    max_speed = 0.4 * math.sqrt(GRAVITY * particulars.length)
    grid = np.concatenate([[0.0], np.arange(0.1, max_speed, step), [max_speed]])
    table = np.array([0.0] + [holtrop_mennen(particulars, float(u), version)["total_N"] for u in grid[1:]])
    grid_list, table_list = grid.tolist(), table.tolist()

    def resistance(u):
        if not 0.0 <= u <= max_speed:
            if u < 0.0:  # pushed astern (a wave group's drift force above the thrust): resisted the same way
                return -resistance(-u)
            raise ValueError(f"speed = {u!r} m/s: above {max_speed:.4g} m/s, Fn = 0.4, the limit of the "
                             "Holtrop-Mennen formulas implemented")
        i = min(int((u - 0.1) / step) + 1, len(grid_list) - 2) if u >= 0.1 else 0
        if grid_list[i] > u:
            i -= 1
        u0, u1 = grid_list[i], grid_list[i + 1]
        r0, r1 = table_list[i], table_list[i + 1]
        return r0 + (r1 - r0) * (u - u0) / (u1 - u0)
    resistance.max_speed = max_speed
    return resistance


class Surge:
    """Surge of the ship: mass m [kg], added mass A11 [kg], thrust deduction t, calm-water resistance R(u)."""

    def __init__(self, mass, added_mass, resistance, thrust_deduction, speed=0.0):
        if not (isinstance(mass, (int, float)) and math.isfinite(mass) and mass > 0):
            raise ValueError(f"mass = {mass!r}: expected the ship's mass > 0 kg")
        if not (isinstance(added_mass, (int, float)) and math.isfinite(added_mass) and added_mass >= 0):
            raise ValueError(f"added_mass = {added_mass!r}: expected the surge added mass A11 >= 0 kg")
        if not callable(resistance):
            raise ValueError(f"resistance = {resistance!r}: expected a function of speed [m/s] giving N")
        if not (isinstance(thrust_deduction, (int, float)) and 0 <= thrust_deduction < 1):
            raise ValueError(f"thrust_deduction = {thrust_deduction!r}: expected 0 <= t < 1")
        self.mass, self.added_mass, self.resistance = float(mass), float(added_mass), resistance
        self.thrust_deduction = float(thrust_deduction)
        self.speed = float(speed)

    @property
    def total_mass(self):
        return self.mass + self.added_mass

    def net_force(self, speed, propeller_thrust, foil_thrust=0.0, wave_resistance=0.0):
        """(1 - t) T + T_foil - R_calm(u) - R_waves [N]."""
        return (1.0 - self.thrust_deduction) * propeller_thrust + foil_thrust - self.resistance(speed) - wave_resistance

    def resistance_slope(self, speed):
        """dR/du [N s/m] by a central difference (R is continuous through rest: -R(-u) astern)."""
        du = max(1e-4 * abs(speed), 1e-4)
        return (self.resistance(speed + du) - self.resistance(speed - du)) / (2.0 * du)

    def step(self, dt, propeller_thrust, foil_thrust=0.0, wave_resistance=0.0):
        """Advance ``dt`` [s] with the forces held; returns the new speed [m/s]."""
        u = self.speed
        f = self.net_force(u, propeller_thrust, foil_thrust, wave_resistance)
        slope = self.resistance_slope(u)
        if slope > 0:
            decay = math.exp(-slope * dt / self.total_mass)
            self.speed = u + f / slope * (1.0 - decay)
        else:
            self.speed = u + f * dt / self.total_mass
        return self.speed

    def snapshot(self):
        return {"speed": self.speed}

    def restore(self, snap):
        self.speed = float(snap["speed"])


def interpolation_weights(speeds, u):
    """(k, theta): a value at speed u is (1 - theta) row k + theta row k+1 of a table at increasing
    ``speeds`` (a list), held at its ends."""
    g = speeds
    if len(g) == 1 or u <= g[0]:
        return 0, 0.0
    if u >= g[-1]:
        return len(g) - 2, 1.0
    k = bisect.bisect_right(g, u) - 1  # g[k] <= u < g[k + 1]
    return k, (u - g[k]) / (g[k + 1] - g[k])


def mean_added_resistance(amplitudes, speeds, rows, u):
    """sum_i a_i^2 T_ii(u) [N]: the mean added resistance at speed u [m/s] of a sea of component amplitudes
    a_i [m], T_ii tabulated at ``speeds`` (rows, as :class:`SlowlyVaryingAddedResistance` takes them)."""
    rows = np.atleast_2d(np.asarray(rows, dtype=float))
    k, theta = interpolation_weights(list(speeds), u)
    row = rows[k] if theta == 0.0 else (1 - theta) * rows[k] + theta * rows[k + 1]
    return float(np.sum(np.asarray(amplitudes, dtype=float) ** 2 * row))


class SlowlyVaryingAddedResistance:
    """R_waves(t) by Newman's approximation (module docstring) from the sea's components and the mean drift
    coefficients T_ii(u) = R_aw(w_i; u) / zeta_a^2 [N/m^2] of each component, tabulated at the ship speeds
    ``speeds`` [m/s] (rows of ``r_aw_per_a2``; one row and no speeds: the same at every speed).

    The force is taken at the ship's running speed u: T_ii(u) linear between the two tabulated speeds about
    u (held at the table's ends), so R_waves(t; u) = (1 - theta) R_k(t) + theta R_k+1(t), R_k the double sum
    with row k -- exact for the interpolated coefficients, since the sum is linear in T.  The phases of the
    difference-frequency terms stay those of the nominal ``speed`` (the hull's linear seakeeping runs
    there: the waves the hull meets are the nominal speed's)."""

    def __init__(self, components, r_aw_per_a2, speed, speeds=None):
        from .waves import WaveSumsOnSteps

        t = np.atleast_2d(np.asarray(r_aw_per_a2, dtype=float))
        n = components.omega.size
        if t.shape[1] != n or not np.all(np.isfinite(t)):
            raise ValueError(f"r_aw_per_a2: expected rows of {n} finite values (one per component), "
                             f"got shape {t.shape}")
        grid = np.zeros(1) if speeds is None else np.asarray(speeds, dtype=float).ravel()
        if grid.size != t.shape[0] or not np.all(np.isfinite(grid)) or np.any(np.diff(grid) <= 0):
            raise ValueError(f"speeds = {list(grid)!r}: expected {t.shape[0]} increasing finite speeds [m/s], one "
                             "per row of r_aw_per_a2")
        self.speeds, self.table = grid, t
        self._grid = grid.tolist()
        c = components.complex_amplitudes(0.0)
        self._amplitudes = components.amplitude
        # Re and Im of A_T(row k) and of A: Im(sum c e^{iwt}) = Re(sum (-i c) e^{iwt})
        columns = [c, -1j * c] + [col for row in t for col in (row * c, -1j * row * c)]
        self._sums = WaveSumsOnSteps(components.encounter_frequency(speed), np.stack(columns, axis=1),
                                     components.ramp)

    def mean(self, u=0.0):
        """The mean added resistance sum_i a_i^2 T_ii(u) [N] (the balance's, at speed u)."""
        return mean_added_resistance(self._amplitudes, self._grid, self.table, u)

    def at(self, t, step=0.0, u=0.0):
        """R_waves [N] at time t [s] and ship speed u [m/s] (ramped twice: it is second order in the
        elevation)."""
        found = self._sums.on_grid(t, step)
        s = self._sums.at(t) if found is None else found[0][found[1]]
        k, theta = interpolation_weights(self._grid, u)
        a_re, a_im = s[0], s[1]
        r = s[2 + 2 * k] * a_re + s[3 + 2 * k] * a_im
        if theta != 0.0:
            r += theta * (s[4 + 2 * k] * a_re + s[5 + 2 * k] * a_im - r)
        return float(r)

    def snapshot(self):
        return self._sums.snapshot()

    def restore(self, snap):
        self._sums.restore(snap)


def slowly_varying_double_sum(components, r_aw_per_a2, t, speed):
    """The same force by the explicit double sum over component pairs (a check of :class:`SlowlyVaryingAddedResistance`;
    O(n^2) per time)."""
    tii = np.asarray(r_aw_per_a2, dtype=float)
    tij = 0.5 * (tii[:, None] + tii[None, :])
    c = components.complex_amplitudes(0.0)
    we = components.encounter_frequency(speed)
    out = []
    for ti in np.atleast_1d(t):
        ci = c * np.exp(1j * we * ti)
        out.append(float(np.real(np.sum(tij * np.outer(ci, np.conj(ci))))) * float(components.ramp(float(ti))) ** 2)
    return np.array(out)


def _main(argv=None):
    import argparse

    ap = argparse.ArgumentParser(prog="python -m flapfoil.models.surge",
                                 description="The surge step against the exact step response (Markdown)")
    ap.parse_args(argv)
    m, a11, c, t_ded, thrust = 5.0e5, 3.5e4, 8.0e3, 0.18, 2.5e4
    M = m + a11
    print("| step h [s] | h R'/M | max relative error, exponential step | max relative error, forward Euler |\n"
          "|---|---|---|---|")
    for h in (0.05, 1.0, 10.0, 30.0, 100.0):
        s = Surge(m, a11, lambda u: c * u, t_ded)
        u_euler, worst, worst_euler = 0.0, 0.0, 0.0
        for k in range(1, int(600 / h) + 1):
            s.step(h, thrust)
            u_euler += h * ((1 - t_ded) * thrust - c * u_euler) / M
            exact = (1 - t_ded) * thrust / c * (1 - math.exp(-c * k * h / M))
            worst = max(worst, abs(s.speed / exact - 1))
            worst_euler = max(worst_euler, abs(u_euler / exact - 1))
        print(f"| {h:g} | {c * h / M:.3g} | {worst:.2e} | {worst_euler:.2e} |")


if __name__ == "__main__":
    _main()
