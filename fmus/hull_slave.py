"""Hull FMU: heave and pitch of the ship in head seas (Cummins' equation, fitted radiation memory).

Thin: FMI variables <-> models.hull_time_domain.  The build replaces the
package name ``_flapfoil_embedded`` by a name unique to this code's content
hash, so FMUs built from different code never share modules in one process.
"""

import json
import os

from pythonfmu import DefaultExperiment, Fmi2Slave

from _flapfoil_embedded import constants, fmu_support, hull_time_domain, waves



class Hull(fmu_support.SlaveSupport, Fmi2Slave):
    author = "flapfoil"
    description = ("Ship heave and pitch in long-crested head seas: Cummins' equation with a state-space fit "
                   "of the radiation memory. Axes x forward, z up; pitch positive bow down, about the rotation centre.")
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=600.0, step_size=0.05)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._init_support()
        d = self.declare
        d("hull_data_set", "parameter", "hull whose fitted model is used (embedded data sets: see resources/hulls)",
          start=self._default_data_set(), kind="string")
        d("speed", "parameter", "ship forward speed U (must be one the hull data set was fitted at)", "m/s",
          constants.PAPER_SPEED)
        self.declare_sea()
        d("initial_heave", "parameter", "heave at t = 0 (free decay)", "m", 0.0)
        d("initial_pitch", "parameter", "pitch at t = 0 (free decay)", "rad", 0.0)
        d("external_heave_force", "input", "external vertical force on the hull, +z up", "N", 0.0)
        d("external_pitch_moment", "input", "external pitch moment about the rotation centre, bow down +", "N.m", 0.0)
        d("heave", "output", "heave of the rotation centre, +z up", "m", 0.0)
        d("pitch", "output", "pitch, bow down +", "rad", 0.0)
        d("heave_velocity", "output", "heave rate", "m/s", 0.0)
        d("pitch_velocity", "output", "pitch rate", "rad/s", 0.0)
        d("heave_acceleration", "output", "heave acceleration", "m/s2", 0.0)
        d("pitch_acceleration", "output", "pitch acceleration", "rad/s2", 0.0)
        d("wave_elevation", "output", "incident wave elevation at the origin (midship, calm waterline)", "m", 0.0)
        d("rotation_centre_x", "output", "longitudinal position of the rotation centre from midship", "m", 0.0)
        self._hull = None

    def _data_sets(self):
        folder = os.path.join(self.resources or "", "hulls")
        if not os.path.isdir(folder):
            return []
        return sorted(f[:-5] for f in os.listdir(folder) if f.endswith(".json"))

    def _default_data_set(self):
        # pythonfmu instantiates the slave with the build folder as resources when it writes the model
        # description, and with the FMU's resources when it runs: the start value is the same in both
        names = self._data_sets()
        return "paper_ship" if not names or "paper_ship" in names else names[0]

    def exit_initialization_mode(self):
        try:
            path = os.path.join(self.resources, "hulls", f"{self.hull_data_set}.json")
            if not os.path.isfile(path):
                raise ValueError(f"hull_data_set = {self.hull_data_set!r}: expected one of {self._data_sets()}")
            with open(path) as fh:
                fits = hull_time_domain.load_fits(json.load(fh))
            model = hull_time_domain.CumminsModel(hull_time_domain.select_fit(fits, float(self.speed)))
            self._hull = hull_time_domain.TimeDomainHull(model, self.sea_components(waves))
            self._hull.set_initial(float(self.initial_heave), float(self.initial_pitch))
            self.rotation_centre_x = float(model.rotation_centre[0])
            self._publish()
        except Exception as err:
            self.fail("exit_initialization_mode", 0.0, err)

    def _publish(self):
        h = self._hull
        (self.heave, self.pitch, self.heave_velocity, self.pitch_velocity, self.heave_acceleration,
         self.pitch_acceleration) = h.motions()
        self.wave_elevation = h.wave_elevation_now

    def do_step(self, current_time, step_size):
        try:
            self._hull.step(current_time, step_size, (self.external_heave_force, self.external_pitch_moment))
            self._publish()
        except Exception as err:
            self.fail("do_step", current_time, err)
        return True

    def internal_state(self):
        return {} if self._hull is None else self._hull.snapshot()

    def restore_internal_state(self, internal):
        if internal and self._hull is not None:
            self._hull.restore(internal)
