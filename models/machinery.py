"""The ship's machinery: engine with its load diagram, gearbox, shaft, and the governors that run it.

Shaft (on the propeller side of the gearbox, Omega the propeller shaft speed [rad/s]):

    I dOmega/dt = eta_S eta_G i Q_E(i Omega) - Q_P

with I the inertia of everything that turns, reflected to the propeller shaft (propeller and entrained
water, shaft, gearbox, and i^2 times the engine's), i = N_E / Omega the gear ratio, eta_G and eta_S the
gearbox's and shaft line's efficiencies, Q_P the propeller's torque behind the hull.  This is the shaft
equation of NTNU's ship-in-transit simulator (Rokseth, BorgeRokseth/ship_in_transit_simulator, models.py,
ShipMachineryModel.shaft_eq: J_p dw/dt = Q_ME / r - k_Q w^2), with the propeller's torque from the
B-series (propeller.py) instead of a quadratic coefficient and the losses as efficiencies instead of a
linear friction.

Engine: the fuel index (load fraction) u in [0, 1] of the torque limit at the engine's speed,
Q_E = u Q_max(N_E).  The torque limit follows a two-stroke/four-stroke load diagram (MAN Energy Solutions,
"Basic principles of ship propulsion"): the mean effective pressure limit (line 5) holds the torque at
most at MCR torque Q_MCR = P_MCR / N_MCR; below the MCR speed the air-supply limit (line 4, P ~ N^2)
lowers it in proportion to the speed, Q_max = Q_MCR N_E / N_MCR; above 105 % of the MCR speed (line 3,
the overspeed limit) the engine gives nothing.  Brake power P_B = Q_E N_E, delivered power P_D = Q_P Omega.

Governors (PI with output limits; the ship-in-transit simulator's PiController limits its integrator, here
the integrator stops while the output is at a limit and the error would drive it further: conditional
integration, no wind-up): the shaft-speed governor sets u from the shaft speed;
for constant power an outer PI on brake power sets the shaft speed the governor holds; for constant ship
speed an outer PI on ship speed does.

numpy only (the machinery FMU embeds it).
"""

from __future__ import annotations

import math
from dataclasses import dataclass


def _positive(name, value, what):
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
        raise ValueError(f"{name} = {value!r}: expected {what} > 0")


def _fraction(name, value, what):
    if not (isinstance(value, (int, float)) and 0 < value <= 1):
        raise ValueError(f"{name} = {value!r}: expected 0 < {what} <= 1")


@dataclass(frozen=True)
class Engine:
    """A diesel engine: MCR power [W] at MCR speed [rad/s], its load diagram's torque limit over speed."""

    mcr_power: float
    mcr_speed: float
    overspeed_fraction: float = 1.05  # line 3
    air_limit: bool = True  # line 4 (P ~ N^2 below the MCR speed); False: constant torque down to standstill

    def __post_init__(self):
        _positive("mcr_power", self.mcr_power, "the engine's maximum continuous rating [W]")
        _positive("mcr_speed", self.mcr_speed, "the engine's speed at MCR [rad/s]")
        if not (isinstance(self.overspeed_fraction, (int, float)) and 1.0 <= self.overspeed_fraction <= 1.2):
            raise ValueError(f"overspeed_fraction = {self.overspeed_fraction!r}: expected 1 <= N_max / N_MCR <= 1.2")

    @property
    def mcr_torque(self):
        return self.mcr_power / self.mcr_speed

    def torque_limit(self, engine_speed):
        """Q_max(N_E) [N m]: the load diagram's torque limit at engine speed N_E [rad/s]."""
        ratio = engine_speed / self.mcr_speed
        if ratio <= 0.0 or ratio > self.overspeed_fraction:
            return 0.0
        return self.mcr_torque * (min(ratio, 1.0) if self.air_limit else 1.0)

    def power_limit(self, engine_speed):
        return self.torque_limit(engine_speed) * engine_speed


@dataclass(frozen=True)
class Transmission:
    """Gearbox ratio i = N_E / Omega and the gearbox's and shaft line's efficiencies."""

    gear_ratio: float = 1.0
    gearbox_efficiency: float = 0.98
    shaft_efficiency: float = 0.99

    def __post_init__(self):
        _positive("gear_ratio", self.gear_ratio, "the gear ratio N_engine / N_propeller")
        _fraction("gearbox_efficiency", self.gearbox_efficiency, "eta_G")
        _fraction("shaft_efficiency", self.shaft_efficiency, "eta_S")

    @property
    def efficiency(self):
        return self.gearbox_efficiency * self.shaft_efficiency

    def shaft_torque(self, engine_torque):
        """Torque reaching the propeller [N m] from the engine's."""
        return self.efficiency * self.gear_ratio * engine_torque


class PIController:
    """u = kp e + ki int e dt, limited to [lower, upper]; the integrator stops while the output is at a limit
    and the error would drive it further (conditional integration: no wind-up).  Discrete, sample time dt."""

    def __init__(self, kp, ki, lower, upper, integral=0.0):
        for name, v in (("kp", kp), ("ki", ki)):
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise ValueError(f"{name} = {v!r}: expected a finite gain >= 0")
        if not lower < upper:
            raise ValueError(f"lower = {lower!r}, upper = {upper!r}: expected lower < upper")
        self.kp, self.ki, self.lower, self.upper = float(kp), float(ki), float(lower), float(upper)
        self.integral = float(integral)
        self.at_limit = False

    def step(self, error, dt):
        u = self.kp * error + self.ki * (self.integral + error * dt)
        if u > self.upper and error > 0 or u < self.lower and error < 0:
            u = self.kp * error + self.ki * self.integral  # hold the integrator
        else:
            self.integral += error * dt
        limited = min(max(u, self.lower), self.upper)
        self.at_limit = limited != u
        return limited

    def snapshot(self):
        return {"integral": self.integral}

    def restore(self, snap):
        self.integral = float(snap["integral"])


def speed_governor_gains(inertia, transmission: Transmission, engine: Engine, shaft_speed, propeller_torque,
                         bandwidth):
    """(kp, ki) of the shaft-speed governor for a closed loop with a double pole at -``bandwidth`` [rad/s]
    on the shaft equation linearised at (Omega_0, Q_P0): I dw = -(2 Q_P0 / Omega_0) w + eta i Q_max du
    (the propeller's torque ~ Omega^2 at a fixed advance ratio)."""
    _positive("bandwidth", bandwidth, "the governor's closed-loop bandwidth [rad/s]")
    gain = transmission.shaft_torque(engine.torque_limit(transmission.gear_ratio * shaft_speed)) / inertia
    if gain <= 0:
        raise ValueError(f"shaft_speed = {shaft_speed!r}: the engine gives no torque there (outside its load "
                         "diagram)")
    damping = 2.0 * propeller_torque / (shaft_speed * inertia)
    kp = max(2.0 * bandwidth - damping, 0.0) / gain
    ki = bandwidth**2 / gain
    return kp, ki


class Machinery:
    """Engine, gearbox and shaft with the shaft-speed governor: the state is the propeller shaft speed Omega.

    :meth:`step` advances one macro step with the propeller's torque given at the step's start (the
    co-simulation's input).  Inside the step the torque is held as a coefficient, Q_P(w) = Q_P0 (w / w_0)^2
    (the propeller's torque at a held advance ratio), not as a value: the propeller's own damping of the
    shaft (dQ_P/dw = 2 Q_P / w, a time constant of a fraction of a second) then acts within the step, and
    the coupling is stable at any macro step.  The governor samples every sub-step (at most
    ``governor_period`` [s]), the shaft equation is integrated with RK4 between samples."""

    def __init__(self, engine: Engine, transmission: Transmission, inertia, governor: PIController,
                 shaft_speed=0.0, governor_period=0.05):
        _positive("inertia", inertia, "the inertia of the rotating parts at the propeller shaft [kg m^2]")
        _positive("governor_period", governor_period, "the governor's sample period [s]")
        if shaft_speed < 0:
            raise ValueError(f"shaft_speed = {shaft_speed!r}: expected >= 0 rad/s (the shaft runs ahead)")
        self.engine, self.transmission, self.inertia, self.governor = engine, transmission, float(inertia), governor
        self.shaft_speed = float(shaft_speed)
        self.fuel_index = 0.0
        self.governor_period = float(governor_period)

    @property
    def engine_speed(self):
        return self.transmission.gear_ratio * self.shaft_speed

    def engine_torque(self, shaft_speed=None, fuel_index=None):
        om = self.shaft_speed if shaft_speed is None else shaft_speed
        u = self.fuel_index if fuel_index is None else fuel_index
        return u * self.engine.torque_limit(self.transmission.gear_ratio * om)

    @property
    def brake_power(self):
        """P_B = Q_E N_E [W]."""
        return self.engine_torque() * self.engine_speed

    def max_shaft_speed(self):
        return self.engine.overspeed_fraction * self.engine.mcr_speed / self.transmission.gear_ratio

    def trim(self, propeller_torque):
        """Start in balance: the fuel index (and the governor's integrator) that holds the current shaft speed
        against ``propeller_torque`` [N m]; refused when the engine cannot give that torque there."""
        available = self.transmission.shaft_torque(self.engine.torque_limit(self.engine_speed))
        if not 0 <= propeller_torque <= available:
            raise ValueError(f"propeller_torque = {propeller_torque!r} N m: expected 0 to {available:.6g} N m, the "
                             f"engine's torque limit at {self.engine_speed * 30 / math.pi:.1f} rpm through the gearbox")
        self.fuel_index = propeller_torque / available if available > 0 else 0.0
        self.governor.integral = self.fuel_index / self.governor.ki if self.governor.ki > 0 else 0.0
        return self.fuel_index

    def derivative(self, shaft_speed, propeller_torque, fuel_index):
        q = self.transmission.shaft_torque(self.engine_torque(shaft_speed, fuel_index))
        return (q - propeller_torque) / self.inertia

    def step(self, dt, shaft_speed_setpoint, propeller_torque, torque_coefficient=None):
        """Advance ``dt`` [s] from the propeller's torque [N m] at the current shaft speed; returns the new
        shaft speed [rad/s].  ``torque_coefficient``: the propeller's Q / Omega^2 [N m s^2] at the shaft speed
        it was computed at, when that is not this shaft's current one (a co-simulation whose propeller
        saw the shaft one exchange earlier: libcosim's fixed-step scheme); the load law is then held
        consistent, Q_P(w) = coefficient w^2, instead of rescaling an older torque to a newer speed."""
        if not 0.0 <= shaft_speed_setpoint <= self.max_shaft_speed():
            raise ValueError(f"shaft_speed_setpoint = {shaft_speed_setpoint!r} rad/s: expected 0 to "
                             f"{self.max_shaft_speed():.4g} rad/s (the engine's overspeed limit through the gearbox)")
        n = max(1, math.ceil(dt / self.governor_period - 1e-9))
        h = dt / n
        w0 = self.shaft_speed
        # the derivative with the constants taken out of the loop (the machinery unit's per-step cost)
        e, tr = self.engine, self.transmission
        ratio, gain = tr.gear_ratio, tr.efficiency * tr.gear_ratio / self.inertia
        q_mcr, n_mcr, n_max, air = e.mcr_torque, e.mcr_speed, e.overspeed_fraction * e.mcr_speed, e.air_limit
        if torque_coefficient is not None:
            k = torque_coefficient / self.inertia
        else:
            k = propeller_torque / (w0 * w0 * self.inertia) if w0 > 0 else 0.0
        q_held = propeller_torque / self.inertia

        def f(w, u):
            ne = ratio * w
            q = 0.0 if ne <= 0.0 or ne > n_max else q_mcr * (min(ne / n_mcr, 1.0) if air else 1.0)
            return gain * u * q - (k * w * w if w0 > 0 or torque_coefficient is not None else q_held)

        w = w0
        for _ in range(n):
            u = self.fuel_index = self.governor.step(shaft_speed_setpoint - w, h)
            k1 = f(w, u)
            k2 = f(w + 0.5 * h * k1, u)
            k3 = f(w + 0.5 * h * k2, u)
            k4 = f(w + h * k3, u)
            w = max(w + h * (k1 + 2 * k2 + 2 * k3 + k4) / 6.0, 0.0)
        self.shaft_speed = w
        return w

    def snapshot(self):
        return {"shaft_speed": self.shaft_speed, "fuel_index": self.fuel_index, "governor": self.governor.snapshot()}

    def restore(self, snap):
        self.shaft_speed, self.fuel_index = float(snap["shaft_speed"]), float(snap["fuel_index"])
        self.governor.restore(snap["governor"])


class SetpointController:
    """An outer loop that sets the shaft speed the governor holds: PI on brake power (constant power) or on
    ship speed (constant ship speed), about a feed-forward shaft speed, limited to the engine's reach."""

    def __init__(self, kind, setpoint, feedforward_shaft_speed, kp, ki, max_shaft_speed, reach=None):
        if kind not in ("power", "ship_speed"):
            raise ValueError(f"kind = {kind!r}: expected 'power' or 'ship_speed'")
        _positive("setpoint", setpoint, "the power [W] or ship speed [m/s] to hold")
        if reach is not None and setpoint > reach:
            what = "brake power [W]" if kind == "power" else "ship speed [m/s]"
            raise ValueError(f"setpoint = {setpoint:.6g}: above the engine's reach, {reach:.6g} {what} at MCR; "
                             "expected a setting within it")
        self.kind, self.setpoint, self.feedforward = kind, float(setpoint), float(feedforward_shaft_speed)
        self.pi = PIController(kp, ki, -self.feedforward, max_shaft_speed - self.feedforward)

    def step(self, measurement, dt):
        """The shaft speed setpoint [rad/s] for the governor from the measured power [W] or ship speed [m/s]."""
        return self.feedforward + self.pi.step(self.setpoint - measurement, dt)


def outer_loop_gains(kind, shaft_speed, brake_power, ship_speed, surge_time_constant, governor_bandwidth,
                     speed_loop_speed_up=4.0):
    """(kp, ki) of the outer loop about the calm-water point.

    Ship speed: the plant is the surge lag, du/dOmega ~ u / Omega at a held advance ratio with time constant
    tau = (m + A11) / (dR/du); a PI whose zero cancels that pole (ki = kp / tau) closes the loop as a first-order
    lag of time constant tau / ``speed_loop_speed_up``: kp = speed_loop_speed_up Omega / u.  The governor
    (bandwidth ~4 rad/s) is far faster than that (tau ~ 100 s for the paper's ship), so the shaft follows.
    Power: P_B ~ Omega^3 through the governor's lag (1 / bandwidth); an integrator alone, critically damped
    on that lag: ki = bandwidth Omega / (12 P_B)."""
    _positive("shaft_speed", shaft_speed, "the calm-water shaft speed [rad/s]")
    if kind == "power":
        _positive("brake_power", brake_power, "the calm-water brake power [W]")
        return 0.0, governor_bandwidth * shaft_speed / (12.0 * brake_power)
    if kind == "ship_speed":
        _positive("ship_speed", ship_speed, "the calm-water ship speed [m/s]")
        _positive("surge_time_constant", surge_time_constant, "the surge time constant [s]")
        kp = speed_loop_speed_up * shaft_speed / ship_speed
        return kp, kp / surge_time_constant
    raise ValueError(f"kind = {kind!r}: expected 'power' or 'ship_speed'")
