"""Fixed-step explicit Runge-Kutta methods as Butcher tableaux (coefficients as data).

rk4:    the classical 4th-order method of the paper (Section 5), 4 stages.
dop853: the 8th-order, 12-stage Dormand-Prince method, its coefficients taken from
        scipy.integrate (the propagating 8th-order solution, used at a fixed step, no
        error estimate). At 100 us it is more accurate than RK4 at 10 us for a third of
        the right-hand-side evaluations (README, "Performance"); its real stability
        interval (h lambda >= -6.39, RK4: -2.785; tests) lets it step up to 220 us past
        RK4's 96 us limit set by the overdamped mode of about -2.9e4 1/s.
"""
import numpy as np
from scipy.integrate._ivp import dop853_coefficients

RK4 = (np.array([[0.0, 0.0, 0.0, 0.0],
                 [0.5, 0.0, 0.0, 0.0],
                 [0.0, 0.5, 0.0, 0.0],
                 [0.0, 0.0, 1.0, 0.0]]),
       np.array([1.0, 2.0, 2.0, 1.0]) / 6.0)

_S = dop853_coefficients.N_STAGES
DOP853 = (np.array(dop853_coefficients.A[:_S, :_S]), np.array(dop853_coefficients.B))

METHODS = {'rk4': RK4, 'dop853': DOP853}


def tableau(name):
    """(a, b) of a method: a shape (s, s) strictly lower triangular, b shape (s,)."""
    try:
        return METHODS[name]
    except KeyError:
        raise ValueError(f'unknown integration method {name!r}: expected one of '
                         f'{", ".join(METHODS)}') from None
