"""Fuel and CO2 in a run's summary: the engine's brake-power record through its SFOC curve, with the run
without the foils on the same waves beside it (docs/voyage.md, "Fuel in a run's summary").

The scenario's section ``fuel:`` names the fuel (its IMO CO2 factor) and the SFOC curve: the Fourth IMO GHG
Study 2020's generic curve for an ``engine_type`` and ``year_of_build``, or the user's ``sfoc_table``.  The
keys are computed by :func:`fuel_statistics` for a system with propulsion (the machinery kind calls it) from
models/fuel.py; the fuel saving at the same speed only at constant speed and when both runs held it.
"""

from __future__ import annotations

from typing import Literal, Optional

from pydantic import Field, model_validator

from flapfoil.models.constants import KNOT

from .sections import Section

#: a run holds "the same speed" when its mean is within this fraction of the setting (as the propulsion's saving)
SPEED_HELD = 0.01


class SfocTable(Section):
    """The user's engine table: load fractions P/MCR and the SFOC at each (the shop test or technical file)."""

    load: list[float] = Field(description="load fractions P/MCR, strictly increasing, in (0, 1.1]")
    sfoc_g_per_kWh: list[float] = Field(description="specific fuel oil consumption at each load [g/kWh]")


class FuelSection(Section):
    """The fuel and the engine's SFOC curve the summary's fuel keys take (``fuel:``)."""

    fuel: str = Field(default="MDO", description="the fuel burned: its IMO MEPC.364(79) CO2 factor (HFO, LFO, MDO, "
                      "LNG, methanol, ...); MDO for the paper ship's high-speed diesel")
    engine_type: str = Field(default="HSD", description="the Fourth IMO GHG Study's engine type (SSD, MSD, HSD, "
                             "LNG-Otto-MS, LBSI, gas_turbine, steam_turbine) for its generic SFOC curve")
    year_of_build: Literal["before_1983", "1984-2000", "after_2001"] = Field(
        default="after_2001", description="the engine's year of build (the Study's Table 19)")
    sfoc_table: Optional[SfocTable] = Field(default=None, description="the user's engine table instead of the "
                                            "Study's curve")
    batches: int = Field(default=10, ge=0, le=1000, description="batches of the 95 % intervals' batch means "
                         "(0: no interval)")

    @model_validator(mode="after")
    def _curve_and_fuel_exist(self):
        from flapfoil.models.fuel import fuel_type

        fuel_type(self.fuel)
        self.curve()
        return self

    def curve(self):
        from flapfoil.models.fuel import SfocCurve

        if self.sfoc_table is not None:
            return SfocCurve.from_table(self.sfoc_table.load, self.sfoc_table.sfoc_g_per_kWh)
        return SfocCurve.imo4(self.engine_type, self.fuel, self.year_of_build)


def held_setting(propulsion):
    """The ship speed [m/s] a constant-speed section holds."""
    kn = propulsion.ship_speed_kn if propulsion.ship_speed_kn is not None else propulsion.design_speed_kn
    return kn * KNOT


def fuel_statistics(section: FuelSection, propulsion, mcr_power, columns, bare):
    """The summary's fuel keys from the run's columns after the ramp (``time``, ``brake_power`` [W],
    ``ship_speed`` [m/s]) and the bare run's on the same times (None: no run without the foils).

    ``fuel_rate_kg_per_h``, ``co2_t_per_day`` (and their ``_ci95_`` intervals, where batch means are honest),
    ``fuel_kg``, ``co2_kg`` over the record; their ``_without_foil`` twins; at constant speed, when both runs
    held the speed within 1 %, ``fuel_saving_at_same_speed_fraction`` = 1 - F/F0 with its interval
    ``fuel_saving_at_same_speed_ci95_fraction`` by batch means on the difference series F0(t) - F(t) of the
    two runs on the same waves, divided by F0's mean; ``fuel_note`` says what was used and what was left out."""
    from flapfoil.models.fuel import batch_means_interval, fuel_from_power_series, fuel_rate

    if columns is None or "brake_power" not in columns or "time" not in columns:
        return {"fuel_note": "no brake-power record: no fuel"}
    curve, out = section.curve(), {}
    notes = [f"{section.fuel} (C_f {_cf(section.fuel)}) through {curve.source}; MCR {mcr_power / 1e3:.6g} kW"]
    t = columns["time"]
    try:
        accounts = {"": fuel_from_power_series(t, columns["brake_power"], mcr_power, curve, section.fuel,
                                               batches=section.batches)}
        if bare is not None and "brake_power" in bare:
            accounts["_without_foil"] = fuel_from_power_series(t, bare["brake_power"], mcr_power, curve,
                                                               section.fuel, batches=section.batches)
    except ValueError as err:  # a load outside the user's table: the run's other keys stay
        return {"fuel_note": f"not computed: {err}"}
    for suffix, acc in accounts.items():
        out.update(acc.as_summary(suffix))
        if acc.fuel_rate_interval_kg_per_h is None and section.batches:
            lag = acc.batch_lag1_autocorrelation
            notes.append(f"no 95 % interval of fuel_rate{suffix}_kg_per_h: " + (
                f"the batch means are correlated (lag-1 {lag:.2f} > 0.5: a record too short against its "
                "correlation time)" if lag is not None else f"fewer than 5 batches of {section.batches}"))
    if propulsion.mode != "constant_speed":
        notes.append(f"{propulsion.mode}: no fuel saving at the same speed (the voyage counts the fuel over the "
                     "distance at the speed each run made)")
    elif "_without_foil" not in accounts:
        notes.append("no run without the foils: no fuel saving")
    else:
        setting = held_setting(propulsion)
        off = [who for who, cols in (("with", columns), ("without", bare))
               if "ship_speed" not in cols or abs(float(cols["ship_speed"].mean()) / setting - 1) > SPEED_HELD]
        if off:
            notes.append(f"no fuel_saving_at_same_speed_fraction: the run {' and '.join(off)} the foils did not "
                         f"hold {setting / KNOT:.6g} kn within 1 % (the engine at its limit in this sea)")
        else:
            f0 = accounts["_without_foil"].fuel_rate_kg_per_h
            difference = fuel_rate(bare["brake_power"], mcr_power, curve) - fuel_rate(columns["brake_power"],
                                                                                       mcr_power, curve)
            mean, interval, _, lag = batch_means_interval(t, difference, section.batches)
            per_h = 3600.0
            out["fuel_saving_at_same_speed_fraction"] = mean * per_h / f0
            if interval is not None:
                out["fuel_saving_at_same_speed_ci95_fraction"] = [v * per_h / f0 for v in interval]
            elif section.batches:
                notes.append("no fuel_saving_at_same_speed_ci95_fraction: " + (
                    f"the batch means of the difference are correlated (lag-1 {lag:.2f} > 0.5)" if lag is not None
                    else "fewer than 5 batches"))
    out["fuel_note"] = "; ".join(notes)
    return out


def _cf(fuel):
    from flapfoil.models.fuel import fuel_type

    return fuel_type(fuel).cf
