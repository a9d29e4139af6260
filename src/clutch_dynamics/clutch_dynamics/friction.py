"""Dry-clutch friction: the friction modes, the lining's mu(v, T) and the clutch capacity.

Friction torque (Gkinis et al. 2019, Eq. 31, times the number of faces Z):
    T_f = Z * mu * F_n * r_eff,   r_eff = 2/3 (r_o^3 - r_i^3) / (r_o^2 - r_i^2)
(uniform pressure). mu depends on the sliding speed v = |slip| * r_v [m/s] and the lining
(disc) temperature T [degC] through a table: mu is bilinear in (T, v) on a rectangular
grid, held at the nearest edge outside it. Table 1's regressed lines mu = a - b v are the
grid v in {0, v_max} (linear in v, so exact up to v_max). The static coefficient is the
value at v = 0 (Table 1's intercept, Section 4).
"""
import csv
from enum import IntEnum
from importlib import resources
from pathlib import Path

import numpy as np
import yaml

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


def table1_lining(name):
    """The new or the worn lining of Table 1 (Gkinis et al. 2019)."""
    data = yaml.safe_load(resources.files(__package__).joinpath(
        'data/gkinis2019_linings.yaml').read_text())['linings']
    if name not in data:
        raise LiningError(f'unknown lining {name!r}: expected one of {", ".join(data)} '
                          'or the path of a CSV table')
    row = data[name]
    temps = np.array(row['temperature [degC]'], dtype=float)
    a = np.array(row['intercept [-]'], dtype=float)
    b = np.array(row['slope [s/m]'], dtype=float)
    speeds = np.array([0.0, TABLE1_MAX_SLIDING_SPEED])
    mu = np.column_stack([a, a - b * TABLE1_MAX_SLIDING_SPEED])
    return LiningTable(name, temps, speeds, mu)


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


def load_lining(name_or_path):
    """'new' / 'worn' (Table 1) or the path of a CSV table."""
    if str(name_or_path) in ('new', 'worn'):
        return table1_lining(str(name_or_path))
    return csv_lining(name_or_path)


def effective_radius(inner_radius, outer_radius):
    """r_eff = 2/3 (r_o^3 - r_i^3)/(r_o^2 - r_i^2) [m], Eq. 31 (uniform pressure)."""
    ri, ro = inner_radius, outer_radius
    return 2.0 / 3.0 * (ro ** 3 - ri ** 3) / (ro ** 2 - ri ** 2)
