"""Parameters of the powertrain model (everything that is not topology), read from YAML.

The file (default: data/gkinis2019_parameters.yaml) has sections whose keys carry their
unit, e.g. ``clutch: {inner_radius [m]: 0.0925}``; a key with another unit is an error.
In Python the parameters are a flat frozen dataclass whose field names carry the unit,
so that overrides (ROS parameters, sweeps) use one name per quantity.
"""
from dataclasses import dataclass, fields, replace
from typing import Optional
from importlib import resources
from pathlib import Path

import numpy as np

from clutch_common import yaml_cache


class ParameterError(ValueError):
    """A parameter file or override that cannot be used."""


@dataclass(frozen=True)
class DrivelineParameters:
    # clutch (Eq. 31)
    clutch_inner_radius_m: float
    clutch_outer_radius_m: float
    friction_faces: float
    sliding_speed_radius_m: float
    max_clamp_load_N: float
    # engine (Eqs. 29-30)
    engine_mean_torque_Nm: float
    engine_harmonic_amplitudes_Nm: tuple
    engine_harmonic_phases_rad: tuple
    firing_frequency_per_revolution: float
    # engine map, governor and brake: ASSUMPTIONS (the paper's engine has a constant mean
    # torque; see the parameter file)
    engine_idle_speed_rad_s: float
    idle_governor_gain_Nm_s_rad: float
    idle_governor_max_torque_Nm: float
    engine_motoring_torque_Nm: float
    engine_full_load_torque_Nm: float
    engine_rated_speed_rad_s: float
    engine_cutoff_speed_rad_s: float
    brake_standstill_speed_m_s: float
    max_brake_torque_Nm: float
    # road load (Eqs. 26-28)
    wheel_radius_m: float
    vehicle_mass_kg: float
    rolling_resistance_coefficient: float
    air_density_kg_m3: float
    frontal_area_m2: float
    drag_coefficient: float
    grade_rad: float
    gravity_m_s2: float
    standstill_speed_m_s: float
    # initial state (Section 5)
    initial_engine_speed_rad_s: float
    # damping (Eqs. 21-23)
    damping_model: str
    damping_ratio: float
    damping_mode: int
    # integrator
    integration_method: str
    step_s: Optional[float]      # None: the model's step (simulator, stability.model_step)


# (section, key in the file) -> field name
_FILE_KEYS = {
    ('clutch', 'inner_radius [m]'): 'clutch_inner_radius_m',
    ('clutch', 'outer_radius [m]'): 'clutch_outer_radius_m',
    ('clutch', 'friction_faces [-]'): 'friction_faces',
    ('clutch', 'sliding_speed_radius [m]'): 'sliding_speed_radius_m',
    ('clutch', 'max_clamp_load [N]'): 'max_clamp_load_N',
    ('engine', 'mean_torque [N m]'): 'engine_mean_torque_Nm',
    ('engine', 'harmonic_amplitudes [N m]'): 'engine_harmonic_amplitudes_Nm',
    ('engine', 'harmonic_phases [rad]'): 'engine_harmonic_phases_rad',
    ('engine', 'firing_frequency_per_revolution [-]'): 'firing_frequency_per_revolution',
    ('engine', 'idle_speed [rad/s]'): 'engine_idle_speed_rad_s',
    ('engine', 'idle_governor_gain [N m s/rad]'): 'idle_governor_gain_Nm_s_rad',
    ('engine', 'idle_governor_max_torque [N m]'): 'idle_governor_max_torque_Nm',
    ('engine', 'motoring_torque [N m]'): 'engine_motoring_torque_Nm',
    ('engine', 'full_load_torque [N m]'): 'engine_full_load_torque_Nm',
    ('engine', 'rated_speed [rad/s]'): 'engine_rated_speed_rad_s',
    ('engine', 'cutoff_speed [rad/s]'): 'engine_cutoff_speed_rad_s',
    ('road_load', 'brake_standstill_speed [m/s]'): 'brake_standstill_speed_m_s',
    ('road_load', 'max_brake_torque [N m]'): 'max_brake_torque_Nm',
    ('road_load', 'wheel_radius [m]'): 'wheel_radius_m',
    ('road_load', 'vehicle_mass [kg]'): 'vehicle_mass_kg',
    ('road_load', 'rolling_resistance_coefficient [-]'): 'rolling_resistance_coefficient',
    ('road_load', 'air_density [kg/m^3]'): 'air_density_kg_m3',
    ('road_load', 'frontal_area [m^2]'): 'frontal_area_m2',
    ('road_load', 'drag_coefficient [-]'): 'drag_coefficient',
    ('road_load', 'grade [rad]'): 'grade_rad',
    ('road_load', 'gravity [m/s^2]'): 'gravity_m_s2',
    ('road_load', 'standstill_speed [m/s]'): 'standstill_speed_m_s',
    ('initial_state', 'engine_speed [rad/s]'): 'initial_engine_speed_rad_s',
    ('damping', 'model'): 'damping_model',
    ('damping', 'damping_ratio [-]'): 'damping_ratio',
    ('damping', 'mode [-]'): 'damping_mode',
    ('integrator', 'method'): 'integration_method',
    ('integrator', 'step [s]'): 'step_s',
}
_TUPLES = {'engine_harmonic_amplitudes_Nm', 'engine_harmonic_phases_rad'}
_POSITIVE = {'clutch_inner_radius_m', 'clutch_outer_radius_m', 'friction_faces',
             'sliding_speed_radius_m', 'max_clamp_load_N', 'wheel_radius_m', 'vehicle_mass_kg',
             'gravity_m_s2', 'standstill_speed_m_s', 'step_s', 'firing_frequency_per_revolution',
             'engine_idle_speed_rad_s', 'idle_governor_gain_Nm_s_rad', 'engine_full_load_torque_Nm',
             'engine_rated_speed_rad_s', 'engine_cutoff_speed_rad_s', 'brake_standstill_speed_m_s'}
_NON_NEGATIVE = {'rolling_resistance_coefficient', 'air_density_kg_m3', 'frontal_area_m2',
                 'drag_coefficient', 'damping_ratio', 'initial_engine_speed_rad_s',
                 'idle_governor_max_torque_Nm', 'engine_motoring_torque_Nm', 'max_brake_torque_Nm'}
DAMPING_MODELS = ('printed', 'proportional')
INTEGRATION_METHODS = ('rk4', 'dop853')      # methods.py

#: step_s values that mean "the model's step" ('model' in a file, 0 as a node parameter)
STEP_FROM_MODEL = ('model', 0, 0.0)

DEFAULT_PARAMETERS = 'gkinis2019_parameters.yaml'
DEFAULT_TOPOLOGY = 'gkinis2019_powertrain.yaml'


def data_path(name):
    """Path of a file shipped in clutch_dynamics/data."""
    return Path(str(resources.files(__package__).joinpath('data', name)))


def _convert(name, value):
    if name in _TUPLES:
        if not isinstance(value, (list, tuple)):
            raise ParameterError(f'{name}: expected a list of numbers, got {value!r}')
        return tuple(_convert('element of ' + name, v) for v in value)
    if name == 'damping_model':
        if value not in DAMPING_MODELS:
            raise ParameterError(f'damping model must be one of {DAMPING_MODELS}, got {value!r}')
        return value
    if name == 'integration_method':
        if value not in INTEGRATION_METHODS:
            raise ParameterError(f'integration method must be one of {INTEGRATION_METHODS}, '
                                 f'got {value!r}')
        return value
    if name == 'step_s' and (value is None or value in STEP_FROM_MODEL):
        return None             # the simulator takes the model's step (stability.model_step)
    if isinstance(value, bool):
        raise ParameterError(f'{name}: expected a number, got {value!r}')
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ParameterError(f'{name}: expected a number, got {value!r}') from None
    if not np.isfinite(number):
        raise ParameterError(f'{name}: must be finite, got {value!r}')
    if name in _POSITIVE and number <= 0:
        raise ParameterError(f'{name}: must be > 0, got {number}')
    if name in _NON_NEGATIVE and number < 0:
        raise ParameterError(f'{name}: must be >= 0, got {number}')
    if name == 'damping_mode':
        if number != int(number) or number < 1:
            raise ParameterError(f'damping_mode: must be an integer >= 1, got {value!r}')
        return int(number)
    return number


def _validate(params):
    if params.clutch_inner_radius_m >= params.clutch_outer_radius_m:
        raise ParameterError('clutch inner radius must be smaller than the outer radius')
    if not (params.engine_idle_speed_rad_s < params.engine_rated_speed_rad_s
            < params.engine_cutoff_speed_rad_s):
        raise ParameterError('engine: idle speed < rated speed < cut-off speed, got '
                             f'{params.engine_idle_speed_rad_s}, {params.engine_rated_speed_rad_s}, '
                             f'{params.engine_cutoff_speed_rad_s} rad/s')
    if len(params.engine_harmonic_amplitudes_Nm) != len(params.engine_harmonic_phases_rad):
        raise ParameterError('engine: harmonic_amplitudes and harmonic_phases must have the '
                             'same length (one amplitude and phase per order of Eq. 30)')
    return params


def load_parameters(path=None, **overrides):
    """Read a parameter file (default: the paper's) and apply overrides by field name."""
    path = Path(path) if path is not None else data_path(DEFAULT_PARAMETERS)
    data = yaml_cache.read(path, ParameterError)
    if not isinstance(data, dict):
        raise ParameterError(f'{path}: expected a mapping of sections')
    values = {}
    for (section, key), name in _FILE_KEYS.items():
        block = data.get(section)
        if not isinstance(block, dict) or key not in block:
            stem = key.split(' [')[0]
            other = [k for k in block if isinstance(k, str) and k.split(' [')[0] == stem] \
                if isinstance(block, dict) else []
            hint = f' (found {other[0]!r}: wrong unit)' if other else ''
            raise ParameterError(f'{path}: missing {section}: {key}{hint}')
        values[name] = _convert(name, block[key])
    params = DrivelineParameters(**values)
    return with_overrides(params, **overrides)


def with_overrides(params, **overrides):
    """A copy of params with some fields replaced (validated like the file's)."""
    known = {f.name for f in fields(DrivelineParameters)}
    unknown = sorted(set(overrides) - known)
    if unknown:
        raise ParameterError(f'unknown parameter(s) {", ".join(unknown)}; known: '
                             f'{", ".join(sorted(known))}')
    converted = {name: _convert(name, value) for name, value in overrides.items()}
    return _validate(replace(params, **converted))
