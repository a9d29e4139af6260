"""Largest stable fixed step of an explicit Runge-Kutta method on a driveline.

An explicit method with tableau (a, b) multiplies a mode of eigenvalue lambda by
R(z) = 1 + z b^T (I - z a)^-1 1 per step, z = h lambda; the step is stable when |R| <= 1
for every decaying mode of the linearised driveline. a is strictly lower triangular, so
a^s = 0 and R is the polynomial 1 + sum_k (b^T a^(k-1) 1) z^k of degree <= s: it is
evaluated by Horner's rule in plain floating point, with no linear solve, so the result
does not depend on which BLAS kernel numpy's OpenBLAS picks for the CPU (a complex solve
at z = -3e4 raised "Singular matrix" in the Haswell and Zen kernels). The polynomial also
bounds the search: |R(z)| > 1 wherever |z| exceeds its Fujiwara root bound, so no z far
outside the stability region is ever evaluated. The stiffest mode of the paper's
driveline is the overdamped gearbox-differential one (about -2.9e4 1/s), so dop853 (real
interval -6.39) is stable up to about 220 us and rk4 (-2.785) up to about 96 us. Past the
limit the integration need not diverge: dop853 at 250 us runs to the end with chattering
locks and nonsense speeds. The eigenvalues are those of the Jacobian of kernel.rhs at
the initial state with the clutch open and locked.

The model's step (model_step): the default integration step is the largest step that
divides the publish period (so every period is whole steps) and keeps two margins, on
the linearised driveline's own eigenvalues:
  - stability: at most STABILITY_MARGIN (0.8) of the method's stability limit;
  - accuracy: every decaying mode's amplification per step within AMPLIFICATION_TOLERANCE
    (0.1) of its exact decay, |R(h lambda) - exp(h lambda)|: the per-period steps of the
    clamp load excite the stiff overdamped modes, which reach the torques through the
    friction's slope, so they must decay about as they should, not merely stay bounded.
On the paper's driveline with dop853 at 1 kHz that is 1/6 ms: 0.76 of the 220 us limit,
amplification error 0.044 on the -2.9e4 1/s mode, and a disc-speed error of 1.2e-10
rad/s against solve_ivp (benchmarks/study_step_limit.py); 200 us (0.91 of the limit) errs
by 0.34 on that mode and by 1.5e-7 rad/s. A driveline without stiff modes gets the period
itself (the two-inertia rig: 1 ms); rk4 on the paper's driveline 1/17 ms.
"""
import cmath
import math
from typing import NamedTuple

import numpy as np

from . import kernel


class StepStabilityWarning(UserWarning):
    """The integration step is beyond the method's stability limit on this driveline."""


def stability_polynomial(tab):
    """Coefficients [c_0, ..., c_d] of R(z) = sum_k c_k z^k of an explicit tableau (a, b):
    c_0 = 1, c_k = b^T a^(k-1) 1, trailing zeros dropped (math.fsum: no BLAS)."""
    a, b = (np.asarray(x, dtype=float).tolist() for x in tab)
    s = len(b)
    if any(a[i][j] != 0.0 for i in range(s) for j in range(i, s)):
        raise ValueError('the tableau is not explicit: a must be strictly lower triangular')
    coefficients, stage = [1.0], [1.0] * s          # stage = a^(k-1) 1
    for _ in range(s):
        coefficients.append(math.fsum(bi * xi for bi, xi in zip(b, stage)))
        stage = [math.fsum(a[i][j] * stage[j] for j in range(i)) for i in range(s)]
    while len(coefficients) > 1 and coefficients[-1] == 0.0:
        coefficients.pop()
    return coefficients


def amplification(tab, z):
    """|R(z)| of a tableau (a, b) at complex z = h lambda."""
    return _horner(stability_polynomial(tab), complex(z))


def _horner(coefficients, z):
    return abs(_polynomial(coefficients, z))


def _polynomial(coefficients, z):
    """R(z) by Horner's rule."""
    value = 0j
    for c in reversed(coefficients):
        value = value * z + c
    return value


def region_radius(coefficients):
    """A radius outside which |R(z)| > 1: Fujiwara's bound on the roots of R(z) - w,
    |w| <= 1 (so |c_0 - w| <= 2); R = 1 (no stage) is stable everywhere: inf."""
    *lower, top = coefficients
    d = len(lower)
    if d == 0:
        return math.inf
    terms = [abs(c) / abs(top) for c in lower]
    terms[0] = 1.0 / abs(top)                       # |c_0 - w| / 2 <= 1
    return 2.0 * max(terms[d - k] ** (1.0 / k) for k in range(1, d + 1))


def eigenvalues(model, q, v, temperature_C=20.0, clamp_load_N=0.0):
    """Eigenvalues [1/s] of the Jacobian d(v, a)/d(q, v), clutch OPEN and LOCKED."""
    n = q.size
    a, out = np.empty(n), np.empty(kernel.N_OUT)

    def derivative(y, mode):
        kernel.rhs(np.ascontiguousarray(y[:n]), np.ascontiguousarray(y[n:]), mode,
                   clamp_load_N, temperature_C, model, a, out)
        return np.concatenate([y[n:], a])
    y0 = np.concatenate([q, v])
    found = []
    for mode in (kernel.OPEN, kernel.LOCKED):
        jac = np.empty((2 * n, 2 * n))
        for j in range(2 * n):
            d = 1e-6 * max(1.0, abs(y0[j]))
            e = np.zeros(2 * n)
            e[j] = d
            jac[:, j] = (derivative(y0 + e, mode) - derivative(y0 - e, mode)) / (2 * d)
        found.extend(np.linalg.eigvals(jac))
    return np.array(found)


def is_stable(tab, h, lambdas):
    """|R(h lambda)| <= 1 for every decaying mode (Re lambda < 0) of lambdas."""
    coefficients = stability_polynomial(tab)
    return _stable(coefficients, region_radius(coefficients), h, _decaying(lambdas))


def _decaying(lambdas):
    return [complex(lam) for lam in lambdas if lam.real < 0]


def _stable(coefficients, radius, h, decaying):
    """Stable at h: every h lambda inside the region's bound (else |R| > 1 without
    evaluating R where it could overflow) and |R(h lambda)| <= 1."""
    return all(abs(h * lam) <= radius and _horner(coefficients, h * lam) <= 1.0 + 1e-12
               for lam in decaying)


def stable_step_limit(tab, lambdas, h_max=1.0):
    """Largest h [s] (to 0.1 %) stable for every decaying mode (h_max if all are).

    The bisection starts inside the region's bound (region_radius / the largest |lambda|),
    so h lambda stays of the order of the stability interval, never large enough to overflow.
    """
    coefficients, decaying = stability_polynomial(tab), _decaying(lambdas)
    radius = region_radius(coefficients)
    if _stable(coefficients, radius, h_max, decaying):
        return h_max
    lo, hi = 0.0, min(h_max, radius / max(abs(lam) for lam in decaying))
    while hi - lo > 1e-3 * hi:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if _stable(coefficients, radius, mid, decaying) else (lo, mid)
    return lo


#: the model's step stays within this share of the method's stability limit [-]
STABILITY_MARGIN = 0.8
#: and every decaying mode's amplification per step within this of exp(h lambda) [-]
AMPLIFICATION_TOLERANCE = 0.1
#: the finest division of the period model_step tries
MAX_STEPS_PER_PERIOD = 100_000


class ModelStep(NamedTuple):
    """The step chosen from the model and what it keeps (module doc)."""

    step_s: float                  # [s], period_s / steps_per_period
    steps_per_period: int
    stability_limit_s: float       # the method's largest stable step on this driveline [s]
    amplification_error: float     # max |R(h lambda) - exp(h lambda)| over decaying modes [-]


def amplification_error(tab, h, lambdas):
    """max over the decaying modes of |R(h lambda) - exp(h lambda)| [-] (0 without any)."""
    coefficients = stability_polynomial(tab)
    errors = [abs(_polynomial(coefficients, h * lam) - cmath.exp(h * lam)) for lam in _decaying(lambdas)]
    return max(errors, default=0.0)


def model_step(tab, lambdas, period_s):
    """The largest step period_s / n (n = 1, 2, ...) within STABILITY_MARGIN of the
    method's stability limit whose amplification_error is at most AMPLIFICATION_TOLERANCE
    (module doc), as a ModelStep; ValueError if no n up to MAX_STEPS_PER_PERIOD does."""
    limit = stable_step_limit(tab, lambdas)
    n = max(1, math.ceil(period_s / (STABILITY_MARGIN * limit)))
    while n <= MAX_STEPS_PER_PERIOD:
        h = period_s / n
        error = amplification_error(tab, h, lambdas)
        if h <= STABILITY_MARGIN * limit and error <= AMPLIFICATION_TOLERANCE:
            return ModelStep(h, n, limit, error)
        n += 1
    raise ValueError(f'no step of at least {period_s / MAX_STEPS_PER_PERIOD:g} s keeps the margins '
                     f'on this driveline (stability limit {limit:g} s): give step_s')
