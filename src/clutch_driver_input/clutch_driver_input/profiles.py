"""Clutch engagement profiles: clamp load [N] or pedal position [1] over time [s].

A profile file is either
- a recorded bag (bag_profile: the commands of a run, played again), or
- a CSV table with a unit header, ``time [s],clamp_load [N]`` or
  ``time [s],pedal_position [1]`` (linear interpolation, default pedal curve), or
- a YAML description (see ``profile_reader``) with inline samples or a CSV beside it,
  interpolation ``linear`` or ``previous``, a pedal curve, and an optional ``repeat`` of
  consecutive engagements (engage, hold, release, dwell; see ``repeat``).

Played value at profile time t [s] (t = 0 when playback starts) is a pure function of
the profile and t: between samples linear (or zero-order hold), before the first sample the
first value, after the last sample (t > ``duration``) the last value, at a step (two
samples at one time) the later value. A pedal profile's clamp load is its pedal position
mapped through the pedal curve; a clamp-load profile's pedal position is NaN (unknown).

Every problem with a file is one ``ProfileError`` (file, line, problem); a Profile is only
returned whole. Size limits are in ``validation``.
"""
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from clutch_driver_input.bag_profile import is_bag, read_bag_samples
from clutch_driver_input.interpolation import interpolate, interpolate_scalar
from clutch_driver_input.pedal_curve import DEFAULT_PEDAL_CURVE, PedalCurve, shipped_pedal_curve
from clutch_driver_input.profile_reader import load_pedal_curve, read_csv_samples, read_yaml_profile
from clutch_driver_input.repeat import expand
from clutch_driver_input.validation import (BRAKE_TORQUE, CLAMP_LOAD, ENGINE_TORQUE_DEMAND,
                                            PEDAL_POSITION, ProfileError)

__all__ = ['Profile', 'ProfileError', 'load_profile', 'shipped', 'shipped_names', 'find_profile']

DATA_DIR = Path(__file__).resolve().parent / 'data'
PROFILE_SUFFIXES = ('.csv', '.yaml', '.yml')


@dataclass(frozen=True, eq=False)
class Profile:
    """A checked, immutable profile.

    times_s : ndarray, shape (n,) [s], non-decreasing, >= 0
    values : ndarray, shape (n,), clamp load [N] or pedal position [1] (see ``signal``)
    """

    path: str
    signal: str                 # 'clamp_load' or 'pedal_position'
    times_s: np.ndarray
    values: np.ndarray
    interpolation: str = 'linear'
    pedal_curve: PedalCurve = None   # used when signal == 'pedal_position'
    description: str = ''
    channels: dict = field(default_factory=dict)   # driver channels {name: ndarray (n,)}
    _lists: dict = field(default=None, repr=False, compare=False)

    def __post_init__(self):
        for array in (self.times_s, self.values, *self.channels.values()):
            array.flags.writeable = False

    @property
    def duration(self):
        """Time of the last sample [s]; after it the last value holds."""
        return float(self.times_s[-1])

    def _signal_at(self, t_s):
        return interpolate(self.times_s, self.values, t_s, self.interpolation)

    def clamp_load_at(self, t_s):
        """Clamp load [N] at profile times ``t_s`` (ndarray of any shape, finite) [s]."""
        if self.signal == CLAMP_LOAD:
            return self._signal_at(t_s)
        return self.pedal_curve.clamp_load_at(self._signal_at(t_s))

    def pedal_position_at(self, t_s):
        """Pedal position [1] at profile times ``t_s`` [s]; NaN for a clamp-load profile."""
        if self.signal == PEDAL_POSITION:
            return self._signal_at(t_s)
        return np.full(np.shape(t_s), np.nan)

    def driver_inputs_at(self, t_s):
        """(engine torque demand [N m], NaN = not commanded; brake torque [N m]) at profile
        times ``t_s`` (ndarray); without the channel: NaN and 0."""
        demand = (interpolate(self.times_s, self.channels[ENGINE_TORQUE_DEMAND], t_s, self.interpolation)
                  if ENGINE_TORQUE_DEMAND in self.channels else np.full(np.shape(t_s), np.nan))
        brake = (interpolate(self.times_s, self.channels[BRAKE_TORQUE], t_s, self.interpolation)
                 if BRAKE_TORQUE in self.channels else np.zeros(np.shape(t_s)))
        return demand, np.where(np.isnan(brake), 0.0, brake)

    def command(self, t_s):
        """What the player publishes at profile time ``t_s`` [s] (float), in one call: (clamp
        load [N], pedal position [1] or NaN for a clamp-load profile, engine torque demand
        [N m] or None when not commanded, brake torque [N m]); the values of clamp_load_at,
        pedal_position_at and driver_inputs_at at that time."""
        lists = self._lists
        if lists is None:                # the samples as Python floats, made on first use
            lists = {name: values.tolist() for name, values in self.channels.items()}
            lists['signal'], lists['time'] = self.values.tolist(), self.times_s.tolist()
            object.__setattr__(self, '_lists', lists)
        t_s, times, mode = float(t_s), lists['time'], self.interpolation
        signal = interpolate_scalar(times, lists['signal'], t_s, mode)
        if self.signal == CLAMP_LOAD:
            load, pedal = signal, math.nan
        else:
            load, pedal = float(self.pedal_curve.clamp_load_at(signal)), signal
        demand = (interpolate_scalar(times, lists[ENGINE_TORQUE_DEMAND], t_s, mode)
                  if ENGINE_TORQUE_DEMAND in self.channels else math.nan)
        brake = (interpolate_scalar(times, lists[BRAKE_TORQUE], t_s, mode)
                 if BRAKE_TORQUE in self.channels else 0.0)
        return load, pedal, (None if math.isnan(demand) else demand), (0.0 if math.isnan(brake) else brake)

    def driver_inputs(self, t_s):
        """driver_inputs_at at one time: (demand [N m] or None when not commanded, brake [N m])."""
        return self.command(t_s)[2:]

    def clamp_load(self, t_s):
        """Clamp load [N] at profile time ``t_s`` [s] (float); equal to clamp_load_at."""
        return self.command(t_s)[0]

    def pedal_position(self, t_s):
        """Pedal position [1] at profile time ``t_s`` [s] (float, NaN when unknown)."""
        return self.command(t_s)[1]


def load_profile(path, bag_source_id=''):
    """Read a profile file (.csv, .yaml, .yml) or a bag (its commands of bag_source_id, '' =
    the source the recorded dynamics node accepted); ProfileError names file, line and problem."""
    suffix = Path(path).suffix.lower()
    if is_bag(path):
        return recorded_profile(path, read_bag_samples(path, bag_source_id))
    if suffix == '.csv':
        samples, interpolation, curve_path, description = read_csv_samples(path), 'linear', None, ''
    elif suffix in ('.yaml', '.yml'):
        spec = read_yaml_profile(path)
        samples = expand(spec.samples, spec.repeat) if spec.repeat else spec.samples
        interpolation, curve_path, description = spec.interpolation, spec.pedal_curve_path, spec.description
    else:
        raise ProfileError(path, None, f"unknown profile format '{suffix}'; expected "
                           f'{", ".join(PROFILE_SUFFIXES)}')
    curve = None
    if samples.signal == PEDAL_POSITION:
        curve = load_pedal_curve(curve_path or shipped_pedal_curve(DEFAULT_PEDAL_CURVE))
    return _profile(path, samples, interpolation, curve, description)


def recorded_profile(path, samples):
    """The Profile of a bag's taken commands (bag_profile samples): their zero-order hold."""
    return _profile(path, samples, 'previous', None, f'the clamp_load commands recorded in {path}')


def _profile(path, samples, interpolation, curve, description):
    return Profile(path=str(path), signal=samples.signal, times_s=samples.times_s, values=samples.values,
                   interpolation=interpolation, pedal_curve=curve, description=description,
                   channels=dict(samples.channels))


def shipped_names():
    """Names of the profiles shipped in ``clutch_driver_input/data/``."""
    return sorted(p.stem for p in DATA_DIR.iterdir() if p.suffix in PROFILE_SUFFIXES)


def shipped(name):
    """Path of the shipped profile ``name`` (e.g. 'gkinis2019_fig2'); ValueError if unknown."""
    for suffix in PROFILE_SUFFIXES:
        path = DATA_DIR / f'{name}{suffix}'
        if path.is_file():
            return path
    raise ValueError(f"no shipped profile '{name}'; shipped: {', '.join(shipped_names())}")


def find_profile(name_or_path):
    """Path of a profile given as an existing file, a recorded bag, or the name of a shipped
    profile."""
    if Path(name_or_path).is_file() or is_bag(name_or_path):
        return Path(name_or_path)
    try:
        return shipped(name_or_path)
    except ValueError:
        raise ProfileError(name_or_path, None, 'no such file, and no shipped profile of that name '
                           f'(shipped: {", ".join(shipped_names())})') from None
