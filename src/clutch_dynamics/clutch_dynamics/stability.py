"""Largest stable fixed step of an explicit Runge-Kutta method on a driveline.

An explicit method with tableau (a, b) multiplies a mode of eigenvalue lambda by
R(z) = 1 + z b^T (I - z a)^-1 1 per step, z = h lambda; the step is stable when |R| <= 1
for every decaying mode of the linearised driveline. The stiffest mode of the paper's
driveline is the overdamped gearbox-differential one (about -2.9e4 1/s), so dop853 (real
interval -6.39) is stable up to about 220 us and rk4 (-2.785) up to about 96 us. Past the
limit the integration need not diverge: dop853 at 250 us runs to the end with chattering
locks and nonsense speeds. The eigenvalues are those of the Jacobian of kernel.rhs at
the initial state with the clutch open and locked.
"""
import numpy as np

from . import kernel


class StepStabilityWarning(UserWarning):
    """The integration step is beyond the method's stability limit on this driveline."""


def amplification(tab, z):
    """|R(z)| of a tableau (a, b) at complex z = h lambda."""
    a, b = tab
    return abs(1 + z * b @ np.linalg.solve(np.eye(b.size) - z * a, np.ones(b.size)))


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
    return all(amplification(tab, h * lam) <= 1.0 + 1e-12 for lam in lambdas if lam.real < 0)


def stable_step_limit(tab, lambdas, h_max=1.0):
    """Largest h [s] (to 0.1 %) stable for every decaying mode (h_max if all are)."""
    if is_stable(tab, h_max, lambdas):
        return h_max
    lo, hi = 0.0, h_max
    while hi - lo > 1e-3 * hi:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if is_stable(tab, mid, lambdas) else (lo, mid)
    return lo
