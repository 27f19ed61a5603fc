"""The scenario's sea as the FMUs take it: their sea parameters, and the same sea built here."""

from __future__ import annotations

import math

SEA_KIND_CODES = {("irregular", "jonswap"): 1, ("irregular", "pierson-moskowitz"): 2}


def sea_parameters(scenario, length):
    sea = scenario.sea
    if sea.kind == "calm":
        kind = 0
    elif sea.kind == "regular":
        kind = 3
    else:
        kind = SEA_KIND_CODES[(sea.kind, sea.spectrum)]
    omega_regular = math.sqrt(2 * math.pi * 9.81 / (sea.wavelength_over_length * length))
    return {"sea_state_kind": kind, "significant_wave_height": sea.hs, "peak_period": sea.tp, "gamma": sea.gamma,
            "n_components": sea.components, "seed": sea.seed, "ramp_duration": sea.ramp,
            "omega_min_factor": sea.omega_min_factor, "omega_max_factor": sea.omega_max_factor,
            "regular_wave_height": sea.height, "regular_wave_frequency": omega_regular,
            "heading_deg": sea.heading_deg, "spreading_s": sea.spreading_s or 0.0}


def sea_components(scenario, length):
    """The sea the FMUs build, built here by the same code (for statistics and the reference model)."""
    from flapfoil.models.waves import RegularWave, SeaState, WaveComponents

    p = sea_parameters(scenario, length)
    if p["sea_state_kind"] == 0:
        return WaveComponents([1.0], [0.0], [0.0], [0.0], scenario.sea.ramp)
    if p["sea_state_kind"] == 3:
        return RegularWave(p["regular_wave_height"], p["regular_wave_frequency"], 0.0, p["ramp_duration"],
                           p["heading_deg"]).components()
    return SeaState.from_parameters(scenario.sea.spectrum, p["significant_wave_height"], p["peak_period"],
                                    p["gamma"], p["n_components"], p["seed"], p["ramp_duration"],
                                    p["omega_min_factor"], p["omega_max_factor"], p["heading_deg"],
                                    scenario.sea.spreading_s).components()
