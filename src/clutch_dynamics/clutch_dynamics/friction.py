"""Dry-clutch friction: the friction modes, the lining's mu(v, T) and the clutch capacity.

Friction torque (Gkinis et al. 2019, Eq. 31, times the number of faces Z):
    T_f = Z * mu * F_n * r_eff,   r_eff = 2/3 (r_o^3 - r_i^3) / (r_o^2 - r_i^2)
(uniform pressure). mu depends on the sliding speed v = |slip| * r_v [m/s] and the lining
(disc) temperature T [degC] through a table: mu is bilinear in (T, v) on a rectangular
grid, held at the nearest edge outside it. Table 1's regressed lines mu = a - b v are the
grid v in {0, v_max} (linear in v, so exact up to v_max). The static coefficient is the
value at v = 0 (Table 1's intercept, Section 4).

A lining's life as a parameter: lining state s in [0, 1], 0 = the new lining, 1 = the
worn one of Table 1 (``state_lining``), named ``'state:<s>'`` (clutch_common.lining_state:
the name and the ASSUMPTION of linear interpolation, exact at both ends): every Table 1
coefficient (intercept and slope, per temperature) is interpolated. The thermal
properties of Table A2 follow the same rule (clutch_thermal.parameters) with the same
names, so the thermal node's lining check matches a dynamics lining given as a state.
"""
import csv
from enum import IntEnum
from importlib import resources
from pathlib import Path

import numpy as np

from clutch_common import yaml_cache
from clutch_common.lining_state import (LINING_STATE_PREFIX, LiningStateError,
                                        between_new_and_worn, lining_state, lining_state_name)

#: Sliding speed up to which the Table 1 lines are used [m/s]; held beyond. The idle slip
#: of 100 rad/s is 10 m/s (Table A1); at 15 m/s the new lining's line is still positive.
#: (The new 20 degC line crosses zero at 22.9 m/s.)
TABLE1_MAX_SLIDING_SPEED = 15.0


class FrictionMode(IntEnum):
    """State of the friction contact; values equal clutch_msgs/ClutchContact.STATE_*.

    OPEN: no clamp load, no torque. SLIPPING_FORWARD: flywheel faster than the disc,
    kinetic torque drives the disc. LOCKED: no slip, the torque needed to keep the halves
    together is within the static capacity. SLIPPING_BACKWARD: disc faster than flywheel.
    """

    OPEN = 0
    SLIPPING_FORWARD = 1
    LOCKED = 2
    SLIPPING_BACKWARD = 3


class LiningError(ValueError):
    """A lining table that cannot be used."""


class LiningTable:
    """mu on a (temperature [degC], sliding speed [m/s]) grid.

    temperatures : shape (m,), strictly increasing [degC]
    speeds       : shape (p,), strictly increasing, starting at 0 [m/s]
    mu           : shape (m, p), finite, > 0 [-]
    """

    def __init__(self, name, temperatures, speeds, mu):
        self.name = name
        self.temperatures = np.ascontiguousarray(temperatures, dtype=float)
        self.speeds = np.ascontiguousarray(speeds, dtype=float)
        self.mu = np.ascontiguousarray(mu, dtype=float)
        if self.mu.shape != (self.temperatures.size, self.speeds.size):
            raise LiningError(f'{name}: mu grid has shape {self.mu.shape}, expected '
                              f'({self.temperatures.size}, {self.speeds.size})')
        for label, axis in (('temperatures', self.temperatures), ('sliding speeds', self.speeds)):
            if axis.size < 1 or not np.all(np.isfinite(axis)) or np.any(np.diff(axis) <= 0):
                raise LiningError(f'{name}: {label} must be finite and strictly increasing')
        if self.speeds[0] != 0.0 or self.speeds.size < 2:
            raise LiningError(f'{name}: sliding speeds must start at 0 m/s and have >= 2 values')
        if not np.all(np.isfinite(self.mu)) or np.any(self.mu <= 0):
            raise LiningError(f'{name}: every friction coefficient must be finite and > 0')

    def __call__(self, sliding_speed, temperature):
        """mu [-] at sliding speed [m/s] (its magnitude) and lining temperature [degC]."""
        from .kernel import lining_mu
        return lining_mu(abs(float(sliding_speed)), float(temperature),
                         self.temperatures, self.speeds, self.mu)

    def static(self, temperature):
        """Static coefficient mu(0, T) [-]."""
        return self(0.0, temperature)


def _table1_rows():
    """{lining: {'temperature [degC]', 'intercept [-]', 'slope [s/m]': ndarray}} of Table 1."""
    data = yaml_cache.load_file(str(resources.files(__package__).joinpath(
        'data/gkinis2019_linings.yaml')))['linings']
    return {name: {key: np.array(values, dtype=float) for key, values in row.items()}
            for name, row in data.items()}


def _table1_grid(name, temperatures, intercepts, slopes):
    """The LiningTable of Table 1 lines mu = a - b v at the given temperatures [degC]."""
    speeds = np.array([0.0, TABLE1_MAX_SLIDING_SPEED])
    mu = np.column_stack([intercepts, intercepts - slopes * TABLE1_MAX_SLIDING_SPEED])
    return LiningTable(name, temperatures, speeds, mu)


def table1_lining(name):
    """The new or the worn lining of Table 1 (Gkinis et al. 2019)."""
    rows = _table1_rows()
    if name not in rows:
        raise LiningError(f'unknown lining {name!r}: expected one of {", ".join(rows)}, '
                          f'a lining state ({LINING_STATE_PREFIX}0.3) or the path of a CSV table')
    row = rows[name]
    return _table1_grid(name, row['temperature [degC]'], row['intercept [-]'], row['slope [s/m]'])


def state_lining(state):
    """Table 1 at lining state s in [0, 1]: every intercept and slope interpolated between the
    new (0) and the worn (1) lining (ASSUMPTION, module doc); named lining_state_name(s)."""
    rows = _table1_rows()
    new, worn = rows['new'], rows['worn']
    temperatures = new['temperature [degC]']
    if not np.array_equal(temperatures, worn['temperature [degC]']):
        raise LiningError('Table 1: the new and the worn lining must share their temperatures '
                          'to be interpolated')
    return _table1_grid(lining_state_name(state), temperatures,
                        between_new_and_worn(new['intercept [-]'], worn['intercept [-]'], state),
                        between_new_and_worn(new['slope [s/m]'], worn['slope [s/m]'], state))


CSV_COLUMNS = ('temperature [degC]', 'sliding_speed [m/s]', 'friction_coefficient [-]')


def csv_lining(path):
    """A user lining: CSV with the columns CSV_COLUMNS, one row per grid point.

    The (temperature, sliding speed) pairs must form a full rectangular grid.
    """
    path = Path(path)
    try:
        with path.open(newline='') as f:
            rows = list(csv.reader(f))
    except OSError as exc:
        raise LiningError(f'{path}: cannot read: {exc.strerror}') from None
    except (UnicodeDecodeError, csv.Error) as exc:
        raise LiningError(f'{path}: not a CSV text file: {exc}') from None
    if not rows or tuple(c.strip() for c in rows[0]) != CSV_COLUMNS:
        raise LiningError(f'{path}: line 1: header must be {",".join(CSV_COLUMNS)}')
    points = {}
    for line, row in enumerate(rows[1:], start=2):
        if not row or all(not c.strip() for c in row):
            continue
        if len(row) != 3:
            raise LiningError(f'{path}: line {line}: expected 3 values, got {len(row)}')
        try:
            t, v, mu = (float(c) for c in row)
        except ValueError:
            raise LiningError(f'{path}: line {line}: not a number: {",".join(row)}') from None
        if not all(np.isfinite([t, v, mu])):
            raise LiningError(f'{path}: line {line}: values must be finite')
        if (t, v) in points:
            raise LiningError(f'{path}: line {line}: duplicate point T={t}, v={v}')
        points[(t, v)] = mu
    temps = sorted({t for t, _ in points})
    speeds = sorted({v for _, v in points})
    if len(points) != len(temps) * len(speeds):
        raise LiningError(f'{path}: the points do not form a full temperature x speed grid')
    mu = np.array([[points[(t, v)] for v in speeds] for t in temps])
    try:
        return LiningTable(str(path), temps, speeds, mu)
    except LiningError as exc:
        raise LiningError(str(exc)) from None


def load_lining(spec):
    """'new' / 'worn' (Table 1), a lining state (a number in [0, 1] or 'state:0.3':
    state_lining) or the path of a CSV table."""
    if str(spec) in ('new', 'worn'):
        return table1_lining(str(spec))
    try:
        state = lining_state(spec)
    except LiningStateError as error:
        raise LiningError(str(error)) from None
    if state is not None:
        return state_lining(state)
    return csv_lining(spec)


def effective_radius(inner_radius, outer_radius):
    """r_eff = 2/3 (r_o^3 - r_i^3)/(r_o^2 - r_i^2) [m], Eq. 31 (uniform pressure)."""
    ri, ro = inner_radius, outer_radius
    return 2.0 / 3.0 * (ro ** 3 - ri ** 3) / (ro ** 2 - ri ** 2)
