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
"""
import math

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
    value = 0j
    for c in reversed(coefficients):
        value = value * z + c
    return abs(value)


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
