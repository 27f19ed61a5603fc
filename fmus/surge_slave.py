"""Surge FMU: the ship's speed as a state (models.surge.Surge), with Newman's slowly varying added resistance.

Thin: FMI variables <-> models.surge.  No direct feedthrough: the speed at t + dt from the forces the master
set for t, held over the step (the surge step is exact for them).
"""

import json
from math import isfinite

from pythonfmu import DefaultExperiment, Fmi2Slave

from _flapfoil_embedded import calm_water_resistance, fmu_support, surge, waves


#: the paper ship's particulars (models/operating_point.paper_ship_particulars), the FMU's default
PAPER_SHIP = ('{"length": 50.0, "beam": 6.7, "draught": 2.8, "displacement_volume": 499.352857927839, "lcb_percent": -0.528427690936318, "midship_coefficient": 0.7955756914928316, "waterplane_coefficient": 0.676495096051795, "wetted_surface": 380.0}')


class Surge(fmu_support.SlaveSupport, Fmi2Slave):
    author = "flapfoil"
    description = ("The ship's surge: (m + A11) du/dt = (1 - t) T_prop + T_foil - R_calm(u) - R_waves(t), "
                   "R_calm Holtrop-Mennen, R_waves the mean added resistance and its slow variation (Newman).")
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=600.0, step_size=0.05)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._init_support()
        d = self.declare
        d("mass", "parameter", "the ship's mass m", "kg", 511836.68, above=0.0)
        d("added_mass", "parameter", "surge added mass A11", "kg", 34793.13, minimum=0.0)
        d("thrust_deduction", "parameter", "thrust deduction fraction t", "1", 0.1756, minimum=0.0, maximum=0.99)
        d("initial_speed", "parameter", "ship speed at the start", "m/s", 5.453111111111111, minimum=0.0)
        d("resistance_particulars", "parameter", "the hull's Holtrop-Mennen particulars, JSON "
          "(calm_water_resistance.ResistanceParticulars; by default the paper ship's)", start=PAPER_SHIP, kind="string")
        d("resistance_version", "parameter", "Holtrop-Mennen version, 1982 or 1984", start=1984, kind="integer")
        d("added_resistance_coefficients", "parameter", "R_aw(w_i)/zeta_a^2 of each wave component [N/m^2], "
          "comma-separated, one row per speed of added_resistance_speeds, rows separated by ';' (empty: no "
          "added resistance)", start="", kind="string")
        d("added_resistance_speeds", "parameter", "the ship speeds [m/s] of the rows of "
          "added_resistance_coefficients, comma-separated, increasing (empty: one row, at every speed)",
          start="", kind="string")
        self.declare_sea()
        d("propeller_thrust", "input", "propeller thrust T_prop", "N", 26217.19027506933)
        d("foil_thrust", "input", "the foils' thrust along +x (several summed)", "N", 0.0)
        d("ship_speed", "output", "ship speed u", "m/s", 5.453111111111111)
        d("calm_water_resistance", "output", "R_calm(u)", "N", 0.0)
        d("wave_resistance", "output", "R_waves(t): mean added resistance and its slow variation", "N", 0.0)
        self._surge = self._waves = None

    def _initialise(self):
        text = str(self.resistance_particulars)
        try:
            particulars = calm_water_resistance.ResistanceParticulars(**json.loads(text))
        except (json.JSONDecodeError, TypeError) as err:
            raise ValueError(f"resistance_particulars = {text!r}: expected the hull's Holtrop-Mennen particulars "
                             f"as a JSON object ({err})") from None
        version = str(int(self.resistance_version))
        if version not in ("1982", "1984"):
            raise ValueError(f"resistance_version = {version}: expected 1982 or 1984")
        self._surge = surge.Surge(float(self.mass), float(self.added_mass),
                                  surge.holtrop_mennen_resistance(particulars, version),
                                  float(self.thrust_deduction), float(self.initial_speed))
        rows = [[self._number("added_resistance_coefficients", v) for v in row.split(",") if v.strip()]
                for row in str(self.added_resistance_coefficients).split(";") if row.strip()]
        speeds = [self._number("added_resistance_speeds", v)
                  for v in str(self.added_resistance_speeds).split(",") if v.strip()]
        self._waves = (surge.SlowlyVaryingAddedResistance(self.sea_components(waves), rows, float(self.initial_speed),
                                                          speeds or None) if rows else None)
        self._outputs(0.0, 0.0)

    def _outputs(self, t, dt):
        self.ship_speed = self._surge.speed
        self.calm_water_resistance = self._surge.resistance(self._surge.speed)
        self.wave_resistance = self._waves.at(t, dt, self._surge.speed) if self._waves is not None else 0.0

    @staticmethod
    def _number(name, text):
        try:
            return float(text)
        except ValueError:
            raise ValueError(f"{name}: {text.strip()!r} is not a number; expected comma-separated numbers") from None

    def _step(self, current_time, step_size):
        u = self._surge.step(step_size, float(self.propeller_thrust), float(self.foil_thrust),
                             self.wave_resistance)
        if not isfinite(u):
            self.not_finite(("ship_speed",), (u,))
        self._outputs(current_time + step_size, step_size)

    def internal_state(self):
        if self._surge is None:
            return {}
        return {"surge": self._surge.snapshot(), "waves": self._waves.snapshot() if self._waves else None,
                "wave_resistance": self.wave_resistance}

    def restore_internal_state(self, internal):
        if internal and self._surge is not None:
            self._surge.restore(internal["surge"])
            if self._waves is not None and internal["waves"] is not None:
                self._waves.restore(internal["waves"])
            self.wave_resistance = float(internal["wave_resistance"])
