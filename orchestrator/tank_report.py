"""The towing tank as `flapfoil foil tank` reports it: C_T and efficiency of a foil in harmonic heave and
pitch against Strouhal number (models/tank.py's tank_test), a row per Strouhal number, the table, the CSV
and the plot.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

#: the tank rows' keys: the names a tank engineer reads (JSON, CSV) <- tank_test's keys
TANK_KEYS = (("St", "strouhal"), ("k", "reduced_frequency"), ("Re", "reynolds"), ("theta0_deg", "theta0_deg"),
             ("alpha_max_reached_deg", "alpha_peak_deg"), ("CT", "thrust_coefficient"),
             ("CP", "power_coefficient"), ("eta", "efficiency"), ("stall_fraction", "stall_fraction"))


@dataclass(frozen=True)
class TankCase:
    """A foil on the carriage: heave amplitude / chord, peak angle of attack, phase of pitch ahead of heave,
    the foil (``geometry``, described in words by ``foil``), carriage speed [m/s], the section data and the
    Reynolds number they are taken at (None: U c / nu)."""

    h0_over_chord: float
    alpha_max_deg: float
    psi_deg: float
    geometry: object
    foil: str
    speed: float
    lift_model: str
    unsteady: bool
    chi: float
    reynolds: float | None = None

    def rows(self, strouhal_numbers):
        """(rows, notes): a row of TANK_KEYS per Strouhal number whose alpha_max can be met; notes in order,
        each (text, warning): a warning goes to the error stream, a note beside the table."""
        from flapfoil.models.tank import AlphaMaxUnreachable, tank_test

        rows, notes = [], []
        for st in strouhal_numbers:
            try:
                r = tank_test(st, self.h0_over_chord, math.radians(self.alpha_max_deg), math.radians(self.psi_deg),
                              self.geometry, self.speed, self.lift_model, self.unsteady, self.chi,
                              reynolds=self.reynolds)
            except AlphaMaxUnreachable as err:
                notes.append((f"St {st:.4g}: {err}: no row", True))
                continue
            row = {key: r[src] for key, src in TANK_KEYS}
            if row["theta0_deg"] < 0:
                notes.append((f"St {st:.4g}: the heave alone gives less than alpha_max: theta0 < 0, the pitch adds "
                              "to the heave-induced angle", False))
            if row["CT"] < 0:
                notes.append((f"St {st:.4g}: C_T = {row['CT']:.3f} < 0: the foil's drag exceeds its thrust", True))
            rows.append(row)
        return rows, notes

    def title(self, rows):
        """The case in one line (the Reynolds number of the first row when it is U c / nu)."""
        model = f"{self.lift_model}, {'Wagner lift + added mass' if self.unsteady else 'quasi-steady'}"
        re_text = (f"Re {self.reynolds:.3g}" if self.reynolds else
                   f"Re = U c / nu = {rows[0]['Re']:.3g}" if rows else "")
        return (f"{self.foil}, U {self.speed:g} m/s, {re_text}; h0/c = {self.h0_over_chord:g}, "
                f"alpha_max = {self.alpha_max_deg:g} deg, psi = {self.psi_deg:g} deg ({model})")


def tank_table_lines(title, rows):
    """The table `flapfoil foil tank` prints: the case, then a row per Strouhal number."""
    lines = [f"towing tank: {title}",
             "     St   k = wc/2U  theta0 [deg]  alpha_max [deg]     C_T    C_P     eta  stalled"]
    lines += [f"  {r['St']:5.3f}  {r['k']:9.3f}  {r['theta0_deg']:12.2f}  {r['alpha_max_reached_deg']:15.2f}  "
              f"{r['CT']:6.3f}  {r['CP']:5.3f}  {r['eta']:6.3f}  {r['stall_fraction']:7.2f}" for r in rows]
    return lines


def write_tank_files(rows, out, title):
    """tank.csv and tank.png of the rows in the folder ``out``; the line that says so."""
    from .plots import plot_tank

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    keys = list(rows[0])
    (out / "tank.csv").write_text(",".join(keys) + "\n" + "\n".join(",".join(f"{r[k]:.6g}" for k in keys)
                                                                        for r in rows) + "\n")
    png = plot_tank(rows, out / "tank.png", title=title)
    return f"wrote {png} and {out / 'tank.csv'}"
