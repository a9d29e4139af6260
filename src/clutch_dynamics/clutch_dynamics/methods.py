"""Fixed-step explicit Runge-Kutta methods as Butcher tableaux (coefficients as data).

rk4:    the classical 4th-order method of the paper (Section 5), 4 stages.
dop853: the 8th-order, 12-stage Dormand-Prince method, its coefficients taken from
        scipy.integrate (the propagating 8th-order solution, used at a fixed step, no
        error estimate). At 100 us it is more accurate than RK4 at 10 us for a third of
        the right-hand-side evaluations (README, "Performance"); its real stability
        interval (h lambda >= -6.39, RK4: -2.785; tests) lets it step up to 220 us past
        RK4's 96 us limit set by the overdamped mode of about -2.9e4 1/s.
"""
import importlib.util
from functools import lru_cache
from pathlib import Path

import numpy as np

RK4 = (np.array([[0.0, 0.0, 0.0, 0.0],
                 [0.5, 0.0, 0.0, 0.0],
                 [0.0, 0.5, 0.0, 0.0],
                 [0.0, 0.0, 1.0, 0.0]]),
       np.array([1.0, 2.0, 2.0, 1.0]) / 6.0)


@lru_cache(maxsize=1)
def _dop853():
    coefficients = _dop853_coefficients()
    stages = coefficients.N_STAGES
    return (np.array(coefficients.A[:stages, :stages]), np.array(coefficients.B))


def _dop853_coefficients():
    """scipy.integrate._ivp.dop853_coefficients (pure data over numpy), read from its file
    without running the scipy.integrate package, whose import takes most of a second of
    every simulator's start (a node's, a sweep worker's); imported as usual if the file
    is not where this scipy keeps it."""
    spec = importlib.util.find_spec('scipy')
    path = Path(spec.origin).parent / 'integrate' / '_ivp' / 'dop853_coefficients.py'
    if not path.is_file():
        from scipy.integrate._ivp import dop853_coefficients
        return dop853_coefficients
    module_spec = importlib.util.spec_from_file_location('_clutch_dop853_coefficients', path)
    module = importlib.util.module_from_spec(module_spec)
    module_spec.loader.exec_module(module)
    return module


METHODS = {'rk4': lambda: RK4, 'dop853': _dop853}


def tableau(name):
    """(a, b) of a method: a shape (s, s) strictly lower triangular, b shape (s,)."""
    try:
        make = METHODS[name]
    except KeyError:
        raise ValueError(f'unknown integration method {name!r}: expected one of '
                         f'{", ".join(METHODS)}') from None
    return make()
