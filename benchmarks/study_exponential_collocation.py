"""Study: a candidate integrator for the 300x target, exponential Gauss collocation.

The driveline's springs and dampers are linear, so y' = A y + N(y) with y = (q, v): N holds
the engine torque, the clutch friction and the road load (Eqs. 26-31) and enters only the
accelerations of the engine, the flywheel, the disc and the wheels. Exponential
collocation takes A exactly, so the two overdamped modes that bound dop853 to 220 us
(study_step_limit.py) bound nothing, and N through its interpolation polynomial on s
Gauss nodes c_j of each step of length h:
    Y(tau) = e^(tau h A) y0 + h sum_j W_j(tau) N_j,  W_j(tau) = int_0^tau e^((tau-r) h A) l_j(r) dr
(l_j the Lagrange basis on the nodes; the W_j from phi-functions, by scipy's expm of an
augmented matrix), with N_j = N(Y(c_j)) found by fixed-point sweeps starting from N(y0).

A numpy prototype: it measures accuracy and N evaluations per ms, not speed, and it
locates no lock-up (the kernel would, on the collocation polynomial). It runs two stretches
of bench_dynamics' scenario, each in one clutch mode, against the solve_ivp reference
(rtol = atol = 1e-13): the slip phase from the start (0-0.1 s) and locked drive from the
reference's state at 0.7 s (0.7-1.2 s).

What it shows (2026-12-17): one step per 1 ms input period, 6 nodes, 6 sweeps: max disc-speed
error 3.8e-10 rad/s slipping, 2.1e-10 locked (4 sweeps suffice there), with 37 and 25
evaluations of N per ms, against dop853's 72 full right-hand sides per ms at 1/6 ms.

    source scripts/env.sh && python benchmarks/study_exponential_collocation.py
"""
import argparse
from math import factorial

import numpy as np
from numpy.polynomial import legendre
from scipy.linalg import expm

from bench_dynamics import LOADS, T_ENDS
from clutch_dynamics import kernel
from clutch_dynamics.reference import ReferenceSolver
from clutch_dynamics.simulator import DrivelineSimulator

TEMPERATURE_C = 20.0
#: (name, clutch mode, first period, periods): stretches of the scenario in one mode each
STRETCHES = (('slipping', kernel.SLIP_FWD, 0, 100), ('locked', kernel.LOCKED, 700, 500))


def linear_part(sim, mode):
    """A (2n x 2n) of the springs and dampers; LOCKED: the clutch halves share their
    acceleration (kernel.rhs's `common`)."""
    n = len(sim.names)
    mass, stiffness, damping = sim.matrices.mass, sim.matrices.stiffness, sim.matrices.damping
    inverse = np.diag(1.0 / np.diag(mass))
    if mode == kernel.LOCKED:
        i1, i2 = sim.names.index(sim.topology.clutch_driving), sim.names.index(sim.topology.clutch_driven)
        row = np.zeros(n)
        row[[i1, i2]] = 1.0 / (mass[i1, i1] + mass[i2, i2])
        inverse[i1] = inverse[i2] = row
    return np.block([[np.zeros((n, n)), np.eye(n)], [-inverse @ stiffness, -inverse @ damping]])


def nonlinear_part(sim, a_matrix, mode):
    """N(y, clamp load) = f(y) - A y, f being kernel.rhs in `mode`."""
    n = len(sim.names)
    acceleration, out = np.empty(n), np.empty(kernel.N_OUT)

    def evaluate(y, clamp_load):
        kernel.rhs(np.ascontiguousarray(y[:n]), np.ascontiguousarray(y[n:]), mode, clamp_load,
                   TEMPERATURE_C, sim.model, acceleration, out)
        return np.concatenate([y[n:], acceleration]) - a_matrix @ y
    return evaluate


def phi_functions(z, count):
    """[e^z, phi_1(z), ..., phi_count(z)] from the top block row of one expm."""
    d = z.shape[0]
    big = np.zeros((d * (count + 1), d * (count + 1)))
    big[:d, :d] = z
    for k in range(count):
        big[d * k:d * (k + 1), d * (k + 1):d * (k + 2)] = np.eye(d)
    top = expm(big)[:d]
    return [top[:, d * k:d * (k + 1)] for k in range(count + 1)]


def collocation_weights(a_matrix, h, nodes):
    """For tau in (c_1 .. c_s, 1): (e^(tau h A), [W_j(tau)]); int_0^tau e^((tau-r)hA) r^k dr
    = tau^(k+1) k! phi_(k+1)(tau h A)."""
    s = nodes.size
    lagrange = np.linalg.inv(np.vander(nodes, s, increasing=True)).T     # l_j(r) = sum_k L[j,k] r^k
    weights = []
    for tau in (*nodes, 1.0):
        phis = phi_functions(tau * h * a_matrix, s)
        monomials = [tau ** (k + 1) * factorial(k) * phis[k + 1] for k in range(s)]
        weights.append((phis[0], [sum(lagrange[j, k] * monomials[k] for k in range(s))
                                  for j in range(s)]))
    return weights


def integrate(y0, loads, nonlinear, weights, h, sweeps):
    """Disc speeds at each period's end and the N evaluations used; steps of h [s]."""
    *stages, (e_end, w_end) = weights
    y, evaluations = y0.copy(), 0
    steps_per_period = round(1e-3 / h)
    ends = []
    for load in loads:
        for _ in range(steps_per_period):
            n_stages = [nonlinear(y, load)] * len(stages)
            evaluations += 1
            for _ in range(sweeps):
                n_stages = [nonlinear(e_i @ y + h * sum(w @ nj for w, nj in zip(w_i, n_stages)), load)
                            for e_i, w_i in stages]
                evaluations += len(stages)
            y = e_end @ y + h * sum(w @ nj for w, nj in zip(w_end, n_stages))
        ends.append(y)
    return np.array(ends), evaluations


def main():
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('--step-ms', type=float, default=1.0, help='step [ms]; 1 ms / step whole')
    parser.add_argument('--nodes', type=int, default=6, help='Gauss nodes per step (default 6)')
    parser.add_argument('--sweeps', type=int, nargs='+', default=[4, 6],
                        help='fixed-point sweeps per step (default 4 6)')
    options = parser.parse_args()
    h = options.step_ms * 1e-3
    nodes = (legendre.leggauss(options.nodes)[0] + 1.0) / 2.0
    sim = DrivelineSimulator.from_config(lining='new')
    n = len(sim.names)
    disc = n + sim.names.index(sim.topology.clutch_driven)
    print(f'exponential Gauss collocation, {options.nodes} nodes, step {options.step_ms:g} ms; '
          f'reference solve_ivp DOP853 rtol = atol = 1e-13')
    print(f'{"stretch":>9} {"sweeps":>6} {"max |d omega_disc| [rad/s]":>27} {"N evaluations / ms":>19}')
    for name, mode, first, periods in STRETCHES:
        reference = ReferenceSolver(sim, rtol=1e-13, atol=1e-13)
        state = np.concatenate([sim.q, sim.v])
        for k in range(first):
            state = reference.advance(T_ENDS[k], LOADS[k], TEMPERATURE_C)[:2 * n]
        if first and reference.mode != mode:
            raise SystemExit(f'the reference is in mode {reference.mode} at {T_ENDS[first - 1]} s, '
                             f'not {mode}: the scenario changed')
        loads = LOADS[first:first + periods]
        truth = np.array([reference.advance(T_ENDS[first + k], loads[k], TEMPERATURE_C)[disc]
                          for k in range(periods)])
        if reference.mode != mode:
            raise SystemExit(f'the reference left mode {mode} in the {name} stretch')
        a_matrix = linear_part(sim, mode)
        weights = collocation_weights(a_matrix, h, nodes)
        for sweeps in options.sweeps:
            ends, evaluations = integrate(state, loads, nonlinear_part(sim, a_matrix, mode),
                                          weights, h, sweeps)
            error = np.max(np.abs(ends[:, disc] - truth))
            print(f'{name:>9} {sweeps:>6} {error:>27.2e} {evaluations / periods:>19.0f}', flush=True)


if __name__ == '__main__':
    main()
