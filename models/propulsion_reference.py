"""The propulsion models coupled in plain Python: the reference a co-simulation of the propulsion units is
checked against, and the command that gives docs/propulsion.md its figures in waves.

One macro step h, inputs held over it as a co-simulation master holds them: the propeller's load from the
shaft speed, the ship speed, the wave's axial velocity and the immersion at the step's start
(propeller.ShipPropeller); the machinery's step with that torque (machinery.Machinery, the governor's
shaft speed from a fixed setting or an outer loop on brake power or ship speed); the surge step with that
thrust, the foil's thrust and Newman's slowly varying added resistance (surge.Surge,
surge.SlowlyVaryingAddedResistance).  The hull's heave and pitch are not in this loop (the hull FMU gives
them at the kinds' level): the immersion here follows the incident elevation over the propeller only.

numpy only.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .constants import KNOT
from .machinery import Engine, Machinery, PIController, SetpointController, Transmission, speed_governor_gains
from .propeller import AxialWaveVelocity
from .surge import SlowlyVaryingAddedResistance, Surge, holtrop_mennen_resistance, soding_surge_added_mass

RECORD = ("time_s", "shaft_speed_rad_s", "ship_speed_m_s", "brake_power_W", "delivered_power_W", "thrust_N",
          "wave_resistance_N", "disc_fraction", "fuel_index")


@dataclass
class PropulsionSystem:
    """The design's models (operating_point.size_propulsion's dict) put together, at a start state."""

    ship_propeller: object
    machinery: Machinery
    surge: Surge

    @classmethod
    def from_design(cls, particulars, design, shaft_speed=None, speed=None, governor_bandwidth=4.0, trim=True,
                    governor_period=0.05):
        op = design["operating_point"]
        engine = Engine(design["mcr_power_W"], design["mcr_engine_speed_rad_s"])
        trans = Transmission(design["gear_ratio"], design["gearbox_efficiency"], design["shaft_efficiency"])
        inertia = design["shaft_inertia_kg_m2"]
        kp, ki = speed_governor_gains(inertia, trans, engine, op.shaft_speed, op.torque, governor_bandwidth)
        w0 = op.shaft_speed if shaft_speed is None else shaft_speed
        mach = Machinery(engine, trans, inertia, PIController(kp, ki, 0.0, 1.0), w0, governor_period)
        m = particulars.rho * particulars.displacement_volume
        a11 = soding_surge_added_mass(particulars.displacement_volume, particulars.length, particulars.rho)
        surge = Surge(m, a11, holtrop_mennen_resistance(particulars, design["version"]),
                      design["factors"].thrust_deduction, op.ship_speed if speed is None else speed)
        system = cls(design["ship_propeller"], mach, surge)
        if trim:
            mach.trim(system.ship_propeller.load(w0, surge.speed).torque)
        return system

    def run(self, duration, dt, shaft_speed_setting, components=None, r_aw_per_a2=None, foil_thrust=0.0,
            added_resistance=None, wave_inflow=True, immersion=True, added_resistance_speeds=None):
        """Advance ``duration`` [s] by steps ``dt``; ``shaft_speed_setting``: a shaft speed [rad/s] or a
        SetpointController (power or ship speed).  A sea (``components``) brings the axial wave velocity and
        the elevation at the propeller, and with ``r_aw_per_a2`` (one value per component, or one row per
        speed of ``added_resistance_speeds``: surge.SlowlyVaryingAddedResistance) Newman's slowly varying
        added resistance at the running speed; ``added_resistance``: a function of time [N] in its
        place.  ``wave_inflow``, ``immersion``: False leaves out the sea's axial velocity at the propeller, or
        its elevation over it (the propeller then stays at its depth at rest).  Returns the record, an array
        with the columns of RECORD."""
        sp, mach, surge = self.ship_propeller, self.machinery, self.surge
        u0 = surge.speed
        inflow = AxialWaveVelocity(components, sp.x, sp.z, u0) if components is not None else None
        waves = (SlowlyVaryingAddedResistance(components, r_aw_per_a2, u0, added_resistance_speeds)
                 if components is not None and r_aw_per_a2 is not None else None)
        rows = []
        t = 0.0
        for _ in range(int(round(duration / dt))):
            u_wave, eta = inflow.at(t, dt) if inflow is not None else (0.0, 0.0)
            load = sp.load(mach.shaft_speed, surge.speed, u_wave if wave_inflow else 0.0,
                           sp.immersion(wave_elevation=eta) if immersion else None)
            r_w = waves.at(t, dt, surge.speed) if waves is not None else (added_resistance(t) if added_resistance else 0.0)
            if isinstance(shaft_speed_setting, SetpointController):
                measured = mach.brake_power if shaft_speed_setting.kind == "power" else surge.speed
                setting = shaft_speed_setting.step(measured, dt)
            else:
                setting = shaft_speed_setting
            delivered = load.torque * mach.shaft_speed
            mach.step(dt, setting, load.torque)
            surge.step(dt, load.thrust, foil_thrust, r_w)
            t += dt
            rows.append((t, mach.shaft_speed, surge.speed, mach.brake_power, delivered, load.thrust, r_w,
                         load.disc_fraction, mach.fuel_index))
        return np.array(rows)


def paper_ship_in_waves(hs=3.0, tp=7.0, duration=2400.0, dt=0.2, power_fraction=0.75, foil_share=0.10,
                        r_aw_peak=4.0e3, seed=3):
    """The paper's ship at constant power in head seas with the four combinations of the wave's axial inflow
    and the immersion loss: rows (inflow, immersion, mean speed, mean-balance speed, emerged fraction, mean
    disc fraction).  R_aw(w)/zeta^2: a curve of the paper ship's order (``r_aw_peak`` [N/m^2] at w_e = 1.3
    rad/s), the balance's methods give the real one at the kinds' level."""
    from .operating_point import paper_ship_propulsion, speed_at_shaft_speed
    from .waves import SeaState

    particulars, design = paper_ship_propulsion()
    op, f = design["operating_point"], design["factors"]
    comps = SeaState.from_parameters(hs=hs, tp=tp, n_components=80, seed=seed).components()
    r_aw = r_aw_peak * np.exp(-((comps.encounter_frequency(op.ship_speed) - 1.3) / 0.4) ** 2)
    rows = []
    for inflow in (True, False):
        for immersion in (True, False):
            system = PropulsionSystem.from_design(particulars, design)
            outer = SetpointController("power", power_fraction * design["mcr_power_W"], op.shaft_speed, 0.0, 2e-5,
                                       system.machinery.max_shaft_speed())
            rec = system.run(duration, dt, outer, comps, r_aw, foil_share * op.resistance, wave_inflow=inflow,
                             immersion=immersion)
            tail = rec[rec[:, 0] > 600.0]
            balance = speed_at_shaft_speed(system.ship_propeller, f.thrust_deduction, system.surge.resistance,
                                           float(np.mean(tail[:, 1])), foil_thrust=foil_share * op.resistance,
                                           added_resistance=float(np.mean(tail[:, 6])))
            rows.append((inflow, immersion, float(np.mean(tail[:, 2])), balance,
                         float(np.mean(tail[:, 7] < 1.0)), float(np.mean(tail[:, 7]))))
    return rows


def calm_water_check(duration=900.0, dt=0.1):
    """The paper's ship at the design shaft speed in calm water, from 80 % of it and of the speed: rows
    (quantity, steady state of the coupled models, operating point)."""
    from .operating_point import paper_ship_propulsion

    particulars, design = paper_ship_propulsion()
    op = design["operating_point"]
    system = PropulsionSystem.from_design(particulars, design, 0.8 * op.shaft_speed, 0.8 * op.ship_speed, trim=False)
    last = system.run(duration, dt, op.shaft_speed)[-1]
    return [("shaft speed [rpm]", last[1] * 30 / np.pi, op.shaft_speed * 30 / np.pi),
            ("ship speed [kn]", last[2] / KNOT, op.ship_speed / KNOT),
            ("delivered power [kW]", last[4] / 1e3, op.delivered_power / 1e3),
            ("brake power [kW]", last[3] / 1e3,
             op.delivered_power / (design["gearbox_efficiency"] * design["shaft_efficiency"]) / 1e3),
            ("thrust [kN]", last[5] / 1e3, op.thrust / 1e3)]


def step_costs(n=3000, dt=0.05):
    """Wall time per step [us] of each model on this machine (the propulsion units' share of a run's time):
    rows (model, microseconds per step)."""
    import time

    from .operating_point import paper_ship_propulsion
    from .waves import SeaState

    particulars, design = paper_ship_propulsion()
    op = design["operating_point"]
    system = PropulsionSystem.from_design(particulars, design)
    sp, mach, surge = system.ship_propeller, system.machinery, system.surge
    comps = SeaState.from_parameters(hs=3.0, tp=7.0, n_components=200, seed=1).components()
    waves = SlowlyVaryingAddedResistance(comps, np.full(comps.omega.size, 1.0e3), op.ship_speed)
    inflow = AxialWaveVelocity(comps, sp.x, sp.z, op.ship_speed)
    cases = {"propeller load (B-series, Reynolds correction)": lambda k: sp.load(op.shaft_speed, op.ship_speed, 0.1, 1.7),
             "machinery step (governor every 0.05 s, RK4)": lambda k: mach.step(dt, op.shaft_speed, op.torque),
             "surge step (tabulated Holtrop-Mennen)": lambda k: surge.step(dt, op.thrust),
             "Newman's slowly varying added resistance (200 components)": lambda k: waves.at(k * dt, dt),
             "axial wave velocity and elevation at the propeller (200 components)": lambda k: inflow.at(k * dt, dt)}
    rows = []
    for name, f in cases.items():
        t0 = time.perf_counter()
        for k in range(n):
            f(k)
        rows.append((name, 1e6 * (time.perf_counter() - t0) / n))
    return rows


def _main(argv=None):
    import argparse

    ap = argparse.ArgumentParser(prog="python -m flapfoil.models.propulsion_reference",
                                 description="The paper's ship at constant power in head seas: mean speed against "
                                             "the mean balance (Markdown)")
    ap.add_argument("--hs", type=float, default=3.0)
    ap.add_argument("--tp", type=float, default=7.0)
    ap.add_argument("--duration", type=float, default=2400.0)
    ap.add_argument("--calm", action="store_true", help="the calm-water steady state against the operating point")
    ap.add_argument("--timing", action="store_true", help="wall time per step of each model")
    args = ap.parse_args(argv)
    if args.timing:
        print("| model | wall time per 0.05 s step [us] |\n|---|---|")
        for name, us in step_costs():
            print(f"| {name} | {us:.1f} |")
        return
    if args.calm:
        print("| quantity | coupled models, steady state | operating point | difference |\n|---|---|---|---|")
        for name, sim, ref in calm_water_check():
            print(f"| {name} | {sim:.4f} | {ref:.4f} | {100 * (sim / ref - 1):+.4f} % |")
        return
    print("| wave inflow at the propeller | immersion loss | mean speed [kn] | mean-balance speed [kn] | "
          "difference | time emerged | mean disc fraction |")
    print("|---|---|---|---|---|---|---|")
    for inflow, imm, u, bal, emerged, beta in paper_ship_in_waves(args.hs, args.tp, args.duration):
        print(f"| {'yes' if inflow else 'no'} | {'yes' if imm else 'no'} | {u / KNOT:.3f} | {bal / KNOT:.3f} | "
              f"{100 * (u / bal - 1):+.2f} % | {100 * emerged:.1f} % | {beta:.4f} |")


if __name__ == "__main__":
    _main()
