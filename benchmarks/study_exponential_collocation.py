"""Study: a candidate integrator for the 300x target, exponential Gauss collocation.

The driveline's springs and dampers are linear, so y' = A y + N(y) with y = (q, v): N holds
the engine torque, the clutch friction and the road load (Eqs. 26-31) and enters only the
accelerations of the engine, the flywheel, the disc and the wheels. Exponential
collocation takes A exactly, so the two overdamped modes that bound dop853 to 220 us
(study_step_limit.py) bound nothing, and N through its interpolation polynomial on s
Gauss nodes c_j of each step of length h:
    Y(tau) = e^(tau h A) y0 + h sum_j W_j(tau) N_j,  W_j(tau) = int_0^tau e^((tau-r) h A) l_j(r) dr
(l_j the Lagrange basis on the nodes; the W_j from phi-functions, by scipy's expm of an
augmented matrix). The N_j = N(Y(c_j)) are found by fixed-point sweeps that start from the
previous step's polynomial extrapolated to the new nodes (the friction part scaled by the
new clamp load); only the six state components N reads (crank angle; engine, flywheel,
disc and wheel speeds) are formed during the sweeps.

A prototype, compiled with numba but not generated for the topology: no lock-up is
located (the kernel would, on the collocation polynomial), no energies are booked and the
clutch is never OPEN. It runs two stretches of bench_dynamics' scenario, each in one clutch
mode, against the solve_ivp reference (rtol = atol = 1e-13): the slip phase from the start
(0-0.1 s) and locked drive from the reference's state at 0.7 s (0.7-1.2 s); then it times
the slip phase against the kernel's dop853 at 1/6 ms, pair by pair.

What it shows (2026-12-17): one step per 1 ms input period, 6 nodes, 3 sweeps: max
disc-speed error 3.9e-10 rad/s slipping and 2.4e-10 locked (2 sweeps suffice there; 6 are
needed slipping without the predictor). Over the slip phase, 10 pairs each, the loop form
ran 1.3-2.4x as fast as the generated dop853 step at 1/6 ms, and with --generated the
straight-line form (the same numbers to the bit) 3.3-3.8x (median 3.7x): 356x and 385x real
time in the last pairs of two runs, against dop853's 96x and 103x.

    source scripts/env.sh && python benchmarks/study_exponential_collocation.py [--generated]
"""
import argparse
import importlib.util
import tempfile
import time
from math import factorial

import numpy as np
from numba import njit
from numpy.polynomial import legendre
from scipy.linalg import expm

from bench_dynamics import LOADS, T_ENDS
from clutch_dynamics import kernel
from clutch_dynamics.reference import ReferenceSolver
from clutch_dynamics.simulator import DrivelineSimulator
from clutch_dynamics.topology import assemble

TEMPERATURE_C = 20.0
#: (name, clutch mode, first period, periods): stretches of the scenario in one mode each
STRETCHES = (('slipping', kernel.SLIP_FWD, 0, 100), ('locked', kernel.LOCKED, 700, 500))
#: N's outputs: accelerations of the engine, the clutch halves and the two wheels
N_OUT = 5


def components(model):
    """Indices into y = (q, v) of N's inputs (crank angle, then the N_OUT speeds) and outputs."""
    n = model.mass.size
    if model.wheel_idx.size != 2:
        raise SystemExit('the study is written for two road-load wheels')
    speeds = [model.ip[kernel.I_ENGINE], model.ip[kernel.I_DRIVING], model.ip[kernel.I_DRIVEN],
              *model.wheel_idx]
    return np.array([model.ip[kernel.I_ENGINE]] + [n + i for i in speeds]), np.array([n + i for i in speeds])


def linear_part(sim, mode):
    """A (2n x 2n) of the springs and dampers (topology.assemble, with the damping the
    kernel uses); LOCKED: the clutch halves share their acceleration (kernel.rhs's `common`)."""
    model, n = sim.model, len(sim.names)
    matrices = assemble(sim.topology, shaft_damping=model.shaft_par[:, 3])
    inverse = np.diag(1.0 / model.mass)
    if mode == kernel.LOCKED:
        i1, i2 = model.ip[kernel.I_DRIVING], model.ip[kernel.I_DRIVEN]
        row = np.zeros(n)
        row[[i1, i2]] = 1.0 / (model.mass[i1] + model.mass[i2])
        inverse[i1] = inverse[i2] = row
    return np.block([[np.zeros((n, n)), np.eye(n)],
                     [-inverse @ matrices.stiffness, -inverse @ matrices.damping]])


@njit(cache=True, _nrt=False)
def nonlinear_torques(x, locked, clamp_load, model, res):
    """N's N_OUT accelerations [rad/s^2] from its inputs x (crank angle, then the speeds of
    the engine, the clutch halves and the wheels): kernel.rhs's engine, friction and road terms."""
    fp, mass, ip, wheel_r = model.fp, model.mass, model.ip, model.wheel_r
    re = fp[kernel.F_ENGINE_RATIO]
    te = kernel.engine_mean_torque(re * x[1], model.u[kernel.U_ENGINE_DEMAND], fp)
    for k in range(model.harm.shape[0]):
        te += model.harm[k, 0] * np.sin((k + 1) * fp[kernel.F_FIRING] * re * x[0] + model.harm[k, 1])
    tf = 0.0
    if not locked:
        tf = fp[kernel.F_TORQUE_PER_MU_N] * clamp_load * kernel.lining_mu(
            abs(x[2] - x[3]) * fp[kernel.F_SLIDING_RADIUS], TEMPERATURE_C, model.temps,
            model.speeds, model.mu)
    speed = fp[kernel.F_WHEEL_RADIUS] * 0.5 * (wheel_r[0] * x[4] + wheel_r[1] * x[5])
    force = (fp[kernel.F_ROLLING_FORCE] * kernel.saturating_tanh(speed / fp[kernel.F_STANDSTILL])
             + fp[kernel.F_DRAG_FACTOR] * speed * abs(speed) + fp[kernel.F_GRADE_FORCE])
    t_road = fp[kernel.F_WHEEL_RADIUS] * force
    i1, i2 = ip[kernel.I_DRIVING], ip[kernel.I_DRIVEN]
    res[0] = re * te / mass[ip[kernel.I_ENGINE]]
    res[1] = -tf / mass[i1]
    res[2] = tf / mass[i2]
    for k in range(2):
        res[3 + k] = -wheel_r[k] * t_road / 2 / mass[model.wheel_idx[k]]


def phi_functions(z, count):
    """[e^z, phi_1(z), ..., phi_count(z)] from the top block row of one expm."""
    d = z.shape[0]
    big = np.zeros((d * (count + 1), d * (count + 1)))
    big[:d, :d] = z
    for k in range(count):
        big[d * k:d * (k + 1), d * (k + 1):d * (k + 2)] = np.eye(d)
    top = expm(big)[:d]
    return [top[:, d * k:d * (k + 1)] for k in range(count + 1)]


class Collocation:
    """The method's matrices for one clutch mode, step h [s] and s nodes, restricted to the
    rows and columns the sweeps use; h is folded into the W's."""

    def __init__(self, sim, mode, h, s):
        model = sim.model
        a_matrix = linear_part(sim, mode)
        inputs, outputs = components(model)
        nodes = (legendre.leggauss(s)[0] + 1.0) / 2.0
        lagrange = np.linalg.inv(np.vander(nodes, s, increasing=True)).T     # l_j(r) = sum_k L[j,k] r^k
        e_stage, w_stage = [], []
        for tau in (*nodes, 1.0):
            phis = phi_functions(tau * h * a_matrix, s)
            # int_0^tau e^((tau-r)hA) r^k dr = tau^(k+1) k! phi_(k+1)(tau h A)
            monomials = [tau ** (k + 1) * factorial(k) * phis[k + 1] for k in range(s)]
            w = [h * sum(lagrange[j, k] * monomials[k] for k in range(s))[:, outputs] for j in range(s)]
            e_stage.append(phis[0])
            w_stage.append(w)
        self.e_nodes = np.array([e[inputs] for e in e_stage[:s]])            # (s, 6, 2n)
        self.w_nodes = np.array([[w[inputs] for w in ws] for ws in w_stage[:s]])  # (s, s, 6, N_OUT)
        self.e_end, self.w_end = e_stage[s], np.array(w_stage[s])           # (2n, 2n), (s, 2n, N_OUT)
        # the polynomial through the nodes at the next step's nodes, 1 + c_i
        self.extrapolate = np.array([[sum(lagrange[j, k] * (1.0 + c) ** k for k in range(s))
                                      for j in range(s)] for c in nodes])
        self.locked = mode == kernel.LOCKED


@njit(cache=True, _nrt=False)
def _copy_rows(dst, src):
    for i in range(src.shape[0]):
        for c in range(src.shape[1]):
            dst[i, c] = src[i, c]


@njit(cache=True, _nrt=False)
def run_steps(y, loads, e_nodes, w_nodes, e_end, w_end, extrapolate, locked, sweeps, model,
              disc, ends, n_now, n_new, base, x, y_next):
    """One step per entry of loads [N] from y (updated in place); ends[k] = y[disc] after
    step k. Scratch: n_now, n_new (s, N_OUT), base (s, 6), x (6), y_next (2n)."""
    s, d = e_nodes.shape[0], y.size
    for p in range(loads.size):
        for i in range(s):                      # e^(c_i h A) y0, the sweeps' fixed part
            for r in range(6):
                acc = 0.0
                for c in range(d):
                    acc += e_nodes[i, r, c] * y[c]
                base[i, r] = acc
        if p == 0:                              # first step: N(y0) at every node
            for r in range(6):
                x[r] = base[0, r]
            for i in range(s):
                nonlinear_torques(x, locked, loads[p], model, n_now[i])
        else:                                   # predictor: last step's polynomial
            scale = loads[p] / loads[p - 1]
            for i in range(s):
                for c in range(N_OUT):
                    acc = 0.0
                    for j in range(s):
                        acc += extrapolate[i, j] * n_now[j, c]
                    n_new[i, c] = acc * scale if c == 1 or c == 2 else acc
            _copy_rows(n_now, n_new)
        for _ in range(sweeps):
            for i in range(s):
                for r in range(6):
                    acc = base[i, r]
                    for j in range(s):
                        for c in range(N_OUT):
                            acc += w_nodes[i, j, r, c] * n_now[j, c]
                    x[r] = acc
                nonlinear_torques(x, locked, loads[p], model, n_new[i])
            _copy_rows(n_now, n_new)
        for r in range(d):
            acc = 0.0
            for c in range(d):
                acc += e_end[r, c] * y[c]
            for j in range(s):
                for c in range(N_OUT):
                    acc += w_end[j, r, c] * n_now[j, c]
            y_next[r] = acc
        for r in range(d):
            y[r] = y_next[r]
        ends[p] = y[disc]


def integrate(method, model, y0, loads, sweeps, disc):
    """Disc speeds [rad/s] after each step (one per load) from y0."""
    s = method.e_nodes.shape[0]
    ends = np.empty(loads.size)
    run_steps(y0.copy(), np.ascontiguousarray(loads), method.e_nodes, method.w_nodes, method.e_end,
              method.w_end, method.extrapolate, method.locked, sweeps, model, disc, ends,
              np.zeros((s, N_OUT)), np.zeros((s, N_OUT)), np.zeros((s, 6)), np.zeros(6),
              np.zeros(y0.size))
    return ends


def generated_steps(method, sweeps, disc, directory):
    """run_steps for one parameter set as straight-line code, the matrices' entries as
    literals (one compile per parameter set: the fastest form, not the kernel's, which
    generates per topology); returns f(y, loads, model, ends, n_now, x)."""
    s, d = method.e_nodes.shape[0], method.e_end.shape[0]
    lines = ['from numba import njit', 'from study_exponential_collocation import nonlinear_torques', '',
             '@njit(_nrt=False)', 'def run(y, loads, model, ends, n_now, x):',
             '    for p in range(loads.size):']
    out = lines.append

    def combination(pairs):
        return ' + '.join(f'{float(a)!r} * {b}' for a, b in pairs if a != 0.0) or '0.0'
    for c in range(d):
        out(f'        y{c} = y[{c}]')
    for i in range(s):
        for r in range(6):
            out(f'        b{i}_{r} = ' + combination((method.e_nodes[i, r, c], f'y{c}') for c in range(d)))
    out('        if p == 0:')
    out('            ' + '; '.join(f'x[{r}] = b0_{r}' for r in range(6)))
    out(f'            nonlinear_torques(x, {method.locked}, loads[p], model, n_now[0])')
    for i in range(s):
        out('            ' + '; '.join(f'm{i}_{c} = n_now[0, {c}]' for c in range(N_OUT)))
    out('        else:')
    out('            scale = loads[p] / loads[p - 1]')
    for i in range(s):
        for c in range(N_OUT):
            value = combination((method.extrapolate[i, j], f'm{j}_{c}') for j in range(s))
            out(f'            t{i}_{c} = ({value})' + (' * scale' if c in (1, 2) else ''))
    for i in range(s):
        out('            ' + '; '.join(f'm{i}_{c} = t{i}_{c}' for c in range(N_OUT)))
    out(f'        for _ in range({sweeps}):')
    for i in range(s):
        for r in range(6):
            out(f'            x[{r}] = b{i}_{r} + ' + combination(
                (method.w_nodes[i, j, r, c], f'm{j}_{c}') for j in range(s) for c in range(N_OUT)))
        out(f'            nonlinear_torques(x, {method.locked}, loads[p], model, n_now[{i}])')
    for i in range(s):                  # all nodes from the last sweep's values (run_steps)
        out('            ' + '; '.join(f'm{i}_{c} = n_now[{i}, {c}]' for c in range(N_OUT)))
    for r in range(d):
        out(f'        y[{r}] = ' + combination(
            [(method.e_end[r, c], f'y{c}') for c in range(d)]
            + [(method.w_end[j, r, c], f'm{j}_{c}') for j in range(s) for c in range(N_OUT)]))
    out(f'        ends[p] = y[{disc}]')
    path = f'{directory}/generated_collocation.py'
    with open(path, 'w') as f:
        f.write('\n'.join(lines) + '\n')
    spec = importlib.util.spec_from_file_location('generated_collocation', path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.run


def check_torques(sim, mode, y, clamp_load):
    """nonlinear_torques equals kernel.rhs minus the linear part, and N is zero elsewhere."""
    model, n = sim.model, len(sim.names)
    inputs, outputs = components(model)
    acceleration, out, res = np.empty(n), np.empty(kernel.N_OUT), np.empty(N_OUT)
    kernel.rhs(y[:n].copy(), y[n:].copy(), mode, clamp_load, TEMPERATURE_C, model, acceleration, out)
    full = np.concatenate([y[n:], acceleration]) - linear_part(sim, mode) @ y
    nonlinear_torques(y[inputs], mode == kernel.LOCKED, clamp_load, model, res)
    rest = np.delete(full, outputs)
    scale = np.max(np.abs(np.concatenate([y[n:], acceleration])))
    if not (np.allclose(full[outputs], res, rtol=1e-9, atol=1e-9 * scale)
            and np.max(np.abs(rest)) <= 1e-9 * scale):
        raise SystemExit(f'nonlinear_torques does not match kernel.rhs: {full[outputs]} vs {res}')


def stretch(sim, mode, first, periods):
    """(the reference's state at the stretch's start, the loads, its disc speeds after each period)."""
    n = len(sim.names)
    disc = n + sim.names.index(sim.topology.clutch_driven)
    reference = ReferenceSolver(sim, rtol=1e-13, atol=1e-13)
    state = np.concatenate([sim.q, sim.v])
    for k in range(first):
        state = reference.advance(T_ENDS[k], LOADS[k], TEMPERATURE_C)[:2 * n]
    loads = LOADS[first:first + periods]
    truth = np.array([reference.advance(T_ENDS[first + k], loads[k], TEMPERATURE_C)[disc]
                      for k in range(periods)])
    if reference.mode != mode:
        raise SystemExit(f'the reference is in mode {reference.mode}, not {mode}: the scenario changed')
    return state, loads, truth


def main():
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('--nodes', type=int, default=6, help='Gauss nodes per 1 ms step (default 6)')
    parser.add_argument('--sweeps', type=int, nargs='+', default=[2, 3, 4],
                        help='fixed-point sweeps per step (default 2 3 4)')
    parser.add_argument('--pairs', type=int, default=10, help='timed pairs (default 10)')
    parser.add_argument('--generated', action='store_true',
                        help='also time the sweeps as straight-line code with the matrices as '
                             'literals (about 20 s to compile)')
    options = parser.parse_args()
    h = 1e-3
    sim = DrivelineSimulator.from_config(lining='new')
    disc = len(sim.names) + sim.names.index(sim.topology.clutch_driven)
    print(f'exponential Gauss collocation, {options.nodes} nodes, one step per 1 ms period; '
          f'reference solve_ivp DOP853 rtol = atol = 1e-13')
    print(f'{"stretch":>9} {"sweeps":>6} {"max |d omega_disc| [rad/s]":>27} {"N evaluations / ms":>19}')
    slip = None
    for name, mode, first, periods in STRETCHES:
        y0, loads, truth = stretch(sim, mode, first, periods)
        check_torques(sim, mode, y0 + 0.01, float(loads[0]))
        method = Collocation(sim, mode, h, options.nodes)
        for sweeps in options.sweeps:
            error = np.max(np.abs(integrate(method, sim.model, y0, loads, sweeps, disc) - truth))
            print(f'{name:>9} {sweeps:>6} {error:>27.2e} {options.nodes * sweeps:>19}', flush=True)
        slip = slip or (method, y0, loads)
    method, y0, loads = slip
    sweeps = 3
    contenders = {'collocation': lambda: integrate(method, sim.model, y0, loads, sweeps, disc)}
    with tempfile.TemporaryDirectory() as directory:
        if options.generated:
            run = generated_steps(method, sweeps, disc, directory)
            ends = np.empty(loads.size)

            def straight_line():
                run(y0.copy(), loads, sim.model, ends, np.zeros((options.nodes, N_OUT)), np.zeros(6))
                return ends
            start = time.perf_counter()
            same = np.max(np.abs(straight_line() - contenders['collocation']()))
            print(f'straight-line form compiled in {time.perf_counter() - start:.0f} s; '
                  f'max difference from the loop form {same:.1e} rad/s')
            contenders['straight-line'] = straight_line
        time_pairs(contenders, loads, options.pairs, sweeps)


def time_pairs(contenders, loads, pairs, sweeps):
    """Each contender against the kernel's dop853 at 1/6 ms on the same loads, pair by pair."""
    DrivelineSimulator.from_config(lining='new', integration_method='dop853', step_s=1e-3 / 6).run(
        T_ENDS[:1], LOADS[:1], np.full(1, TEMPERATURE_C))                   # compiled, loaded
    ratios = {name: [] for name in contenders}
    simulated = loads.size * 1e-3
    for _ in range(pairs):
        for name, contender in contenders.items():
            kernel_run = DrivelineSimulator.from_config(lining='new', integration_method='dop853',
                                                        step_s=1e-3 / 6)
            start = time.perf_counter()
            kernel_run.run(T_ENDS[:loads.size], loads, np.full(loads.size, TEMPERATURE_C))
            t_dop853 = time.perf_counter() - start
            start = time.perf_counter()
            contender()
            t_contender = time.perf_counter() - start
            ratios[name].append(t_dop853 / t_contender)
    for name, values in ratios.items():
        print(f'slip phase, {pairs} pairs: {name} ({sweeps} sweeps) is {np.min(values):.2f}-'
              f'{np.max(values):.2f}x (median {np.median(values):.2f}x) as fast as the kernel\'s '
              f'dop853 at 1/6 ms')
    print(f'last pair: {list(contenders)[-1]} {simulated / t_contender:.0f}x, dop853 '
          f'{simulated / t_dop853:.0f}x real time')

if __name__ == '__main__':
    main()
