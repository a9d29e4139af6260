"""What a sweep axis changes in a run, and the range in which the model is valid for it.

One point of a sweep is the base scenario with some values set by name:

- ``engagement_time_s`` [s]: the profile played faster or slower so that it reaches its
  peak clamp load at this time (the shipped Fig. 2 reconstruction reaches 10 kN at 0.5 s):
  load(t) = profile(t * T_peak / engagement_time_s), the hold after it stretched alike;
- ``clamp_load_peak_N`` [N]: the profile's clamp loads scaled so that its peak is this value;
- ``lining_state`` [-]: the lining between new (0) and worn (1), Table 1 and Table A2
  interpolated (clutch_dynamics.friction.state_lining);
- a scenario key that changes the offline run: ``SCENARIO_KEYS``;
- a driveline parameter (clutch_dynamics.parameters.DrivelineParameters field, e.g.
  ``engine_mean_torque_Nm``, ``vehicle_mass_kg``, ``grade_rad``) or a thermal parameter
  (clutch_thermal.parameters.ThermalParameters field, e.g. ``initial_temperature_C``).

Validated ranges: the model's own checks (scenario.validate, the parameter loaders) plus
``RANGES`` and two that depend on the point's models: ``clamp_load_peak_N`` at most the
dynamics' ``max_clamp_load_N`` (the input guard clamps above it), ``initial_temperature_C``
inside the friction table's temperatures (20-90 degC for Table 1: mu(T) is held outside).
Every problem is an AxisError naming the axis. No rclpy, no simulation here.
"""
import difflib
import math
from dataclasses import dataclass, field, fields
from functools import lru_cache

import numpy as np

from clutch_bringup import profile_periods
from clutch_bringup import scenario as scn
from clutch_driver_input.profiles import ProfileError, load_profile
from clutch_dynamics.friction import LiningError, load_lining
from clutch_dynamics.node_parameters import PHYSICS as DYNAMICS_PHYSICS
from clutch_dynamics.parameters import DrivelineParameters, ParameterError
from clutch_dynamics.parameters import load_parameters as load_driveline_parameters
from clutch_thermal.parameters import ThermalParameterError, ThermalParameters
from clutch_thermal.parameters import load_parameters as load_thermal_parameters

ENGAGEMENT_TIME = 'engagement_time_s'
CLAMP_LOAD_PEAK = 'clamp_load_peak_N'
LINING_STATE = 'lining_state'
NAMED_AXES = (ENGAGEMENT_TIME, CLAMP_LOAD_PEAK, LINING_STATE)
#: scenario keys that change the offline coupled run
SCENARIO_KEYS = ('lining', 'profile', 'duration_s', 'publish_rate_hz', 'thermal_coupling',
                 'lining_temperature_C')
DRIVELINE_KEYS = tuple(f.name for f in fields(DrivelineParameters) if f.type is not tuple)
THERMAL_KEYS = tuple(f.name for f in fields(ThermalParameters) if f.name != 'lining')
TEXT_KEYS = ('lining', 'profile', 'damping_model', 'integration_method')
BOOL_KEYS = ('thermal_coupling',)
#: validated ranges beyond the model's own checks: name -> (low, high, why)
RANGES = {
    LINING_STATE: (0.0, 1.0, '0 = new, 1 = worn'),
    ENGAGEMENT_TIME: (1e-3, 600.0, 'the time the profile reaches its peak clamp load'),
    'grade_rad': (*DYNAMICS_PHYSICS['grade_rad'][1:], 'road grade delta of Eq. 27, as dynamics_node '
                  'accepts it'),
}


class AxisError(ValueError):
    """A value the model cannot take for an axis; str() is the problem, .axis the name."""

    def __init__(self, axis, problem):
        self.axis, self.problem = axis, problem
        super().__init__(problem)


def kind(name):
    """'named', 'scenario', 'driveline' or 'thermal'; None for a name no run knows."""
    for label, names in (('named', NAMED_AXES), ('scenario', SCENARIO_KEYS),
                         ('driveline', DRIVELINE_KEYS), ('thermal', THERMAL_KEYS)):
        if name in names:
            return label
    return None


def unknown_name_problem(name):
    """The one-line problem for a name that is no axis, with the nearest known names."""
    close = difflib.get_close_matches(name, NAMED_AXES + SCENARIO_KEYS + DRIVELINE_KEYS + THERMAL_KEYS, 3)
    hint = f" (did you mean {', '.join(close)}?)" if close else ''
    return (f'unknown axis{hint}; an axis is one of {", ".join(NAMED_AXES)}, a scenario key '
            f'({", ".join(SCENARIO_KEYS)}), a driveline parameter (e.g. engine_mean_torque_Nm, '
            'vehicle_mass_kg, grade_rad) or a thermal parameter (e.g. initial_temperature_C)')


def value_problem(name, value):
    """Why value cannot be a value of axis name (its type or a RANGES bound), or None."""
    if name == 'lining':
        ok, expected = isinstance(value, str) and value != '', \
            'a lining name (new, worn, state:0.3 or a .csv table; a number belongs on lining_state)'
    elif name in TEXT_KEYS:
        ok, expected = isinstance(value, str) and value != '', 'a non-empty string'
    elif name in BOOL_KEYS:
        ok, expected = isinstance(value, bool), 'true or false'
    else:
        ok = isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
        expected = 'a finite number'
    if not ok:
        return f'{value!r} is not {expected}'
    if name in RANGES:
        low, high, why = RANGES[name]
        if not low <= value <= high:
            return f'{value!r} is outside the validated range [{low:g}, {high:g}] ({why})'
    return None


@dataclass
class PointConfiguration:
    """One point as a run: the scenario and what the axes change beyond it."""

    scenario: scn.Scenario
    engagement_time_s: float = None       # None: the profile's own timing
    clamp_load_peak_N: float = None       # None: the profile's own loads
    driveline_overrides: dict = field(default_factory=dict)
    thermal_overrides: dict = field(default_factory=dict)

    def simulate_arguments(self):
        """Keyword arguments of coupled.simulate (no loads, no models)."""
        arguments = scn.simulate_arguments(self.scenario)
        arguments['dynamics_overrides'] = {**arguments['dynamics_overrides'], **self.driveline_overrides}
        arguments['thermal_overrides'] = {**arguments['thermal_overrides'], **self.thermal_overrides}
        return arguments

    @property
    def thermal_lining(self):
        return scn.thermal_lining(self.scenario)


def configure(base, values):
    """PointConfiguration of base (a Scenario) with values {axis name: value} applied.

    Raises AxisError for an unknown name, a bad value or a scenario that does not validate.
    """
    changes, config = {}, PointConfiguration(base)
    for name, value in values.items():
        group = kind(name)
        if group is None:
            raise AxisError(name, unknown_name_problem(name))
        problem = value_problem(name, value)
        if problem:
            raise AxisError(name, problem)
        if name == LINING_STATE:
            changes['lining'] = value
        elif name in (ENGAGEMENT_TIME, CLAMP_LOAD_PEAK):
            setattr(config, name, float(value))
        elif group == 'scenario':
            changes[name] = value
        else:
            overrides = config.driveline_overrides if group == 'driveline' else config.thermal_overrides
            overrides[name] = value
    if LINING_STATE in values and 'lining' in values:
        raise AxisError(LINING_STATE, 'lining_state and lining both set the lining: use one')
    try:
        config.scenario = base.replace(**changes)
    except scn.ScenarioError as error:
        axis = LINING_STATE if error.key == 'lining' and LINING_STATE in values else error.key
        raise AxisError(axis, error.problem) from None
    return config


def check_models(config, driveline, lining, thermal):
    """The checks that need the point's models: driveline (DrivelineParameters), lining
    (LiningTable), thermal (ThermalParameters, or None without thermal coupling)."""
    peak = config.clamp_load_peak_N
    if peak is not None and not 0.0 < peak <= driveline.max_clamp_load_N:
        raise AxisError(CLAMP_LOAD_PEAK, f'{CLAMP_LOAD_PEAK} {peak!r} N is outside (0, max_clamp_load_N = '
                        f'{driveline.max_clamp_load_N:g} N] (the input guard clamps larger loads)')
    if thermal is not None:
        low, high = float(lining.temperatures[0]), float(lining.temperatures[-1])
        if not low <= thermal.initial_temperature_C <= high:
            raise AxisError('initial_temperature_C', f'initial_temperature_C {thermal.initial_temperature_C!r} '
                            'degC is outside '
                            f'the friction table temperatures [{low:g}, {high:g}] degC (mu(T) is held '
                            'outside them)')


def check(config):
    """Load the point's parameter sets (no simulator) and run check_models on them;
    AxisError names the axis (or scenario key) that a loader rejects."""
    arguments = config.simulate_arguments()
    try:
        driveline = load_driveline_parameters(arguments['dynamics_parameters'],
                                              **arguments['dynamics_overrides'])
    except ParameterError as error:
        raise AxisError(_named(error, config.driveline_overrides), str(error)) from None
    try:
        lining = load_lining(arguments['lining'])
    except LiningError as error:           # a CSV table (states are checked by RANGES)
        raise AxisError('lining', str(error)) from None
    thermal = None
    if arguments['thermal_coupling']:
        try:
            thermal = load_thermal_parameters(arguments['thermal_parameters'], config.thermal_lining,
                                              **arguments['thermal_overrides'])
        except ThermalParameterError as error:
            raise AxisError(_named(error, config.thermal_overrides), str(error)) from None
    check_models(config, driveline, lining, thermal)


def _named(error, overrides):
    """The override a parameter loader's message names (its first word names the field)."""
    return next((name for name in overrides if name in str(error)), 'parameters')


class _TimeScaledProfile:
    """A profile played at profile time t * ratio (engagement_time_s)."""

    def __init__(self, profile, ratio):
        self.profile, self.ratio = profile, ratio

    def clamp_load_at(self, t_s):
        return self.profile.clamp_load_at(t_s * self.ratio)

    def driver_inputs_at(self, t_s):
        return self.profile.driver_inputs_at(t_s * self.ratio)


def peak_of(profile):
    """(first time the profile reaches its highest clamp load [s], that load [N])."""
    loads = profile.clamp_load_at(profile.times_s)
    index = int(np.argmax(loads))
    return float(profile.times_s[index]), float(loads[index])


@lru_cache(maxsize=16)
def _load_profile(path):
    return load_profile(path)


def profile_of(s):
    """The clutch_driver_input Profile scenario s plays (each file read once per process)."""
    try:
        return _load_profile(str(scn.profile_path(s)))
    except scn.ScenarioError as error:
        raise AxisError('profile', error.problem) from None
    except (ProfileError, OSError) as error:
        raise AxisError('profile', str(error)) from None


def played_profile(config):
    """The point's profile as it is played: time-scaled by engagement_time_s if given."""
    s = config.scenario
    profile = profile_of(s)
    if config.engagement_time_s is None:
        return profile
    peak_time_s, _ = peak_of(profile)
    if not peak_time_s > 0.0:
        raise AxisError(ENGAGEMENT_TIME, f'profile {s.profile} has its peak clamp load at '
                        't = 0 s: no engagement to stretch')
    return _TimeScaledProfile(profile, peak_time_s / config.engagement_time_s)


def driver_inputs(config):
    """The point's engine torque demands and brake torques (coupled.simulate keywords), on
    the played profile's time scale."""
    s = config.scenario
    return profile_periods.profile_driver_inputs(played_profile(config), s.periods, s.period_ns)


def clamp_loads(config):
    """Clamp loads [N] of the point's periods: its profile as coupled.profile_loads plays
    it, time-scaled and load-scaled by the point's axes. Without those axes exactly
    scenario.clamp_loads of the scenario."""
    s = config.scenario
    _, peak_N = peak_of(profile_of(s))
    loads = profile_periods.profile_loads(played_profile(config), s.periods, s.period_ns)
    if config.clamp_load_peak_N is not None:
        if not peak_N > 0.0:
            raise AxisError(CLAMP_LOAD_PEAK, f'profile {s.profile} never applies a clamp load')
        loads = loads * (config.clamp_load_peak_N / peak_N)
    return loads
