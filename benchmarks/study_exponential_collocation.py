"""Study: exponential Gauss collocation as the kernel's integrator, for the 300x target.

collocation_method.py is the method with everything the kernel's dop853 path has: all
four clutch modes, the events (where the mode changes, the kernel's dop853 takes the
step and locates them), the four energy books, the driver inputs. This study runs it over
bench_dynamics' scenario (2 s: the Fig. 2 engagement over 0.5 s, then 10 kN held; new
lining, 1 ms periods) at one step per period for several node counts and sweep counts,
against the solve_ivp reference (rtol = atol = 1e-13), and times each against the kernel's
generated dop853 step at 1/6 ms (its accuracy: 1.2e-10 rad/s) pair by pair.

What it shows (2026-12-17): the clamp load is a staircase, a new value every 1 ms period,
and each step excites the overdamped modes (about -2.9e4 1/s), which reach N through the
friction's fall with slip speed; N's polynomial follows that transient only with more
nodes (the worn lining, whose mu falls 10x more slowly, errs about 10x less per step).
Max disc-speed error over the 2 s (kernel dop853 at 1/6 ms: 1.2e-10 rad/s):

    nodes  3 sweeps   4 sweeps   (up to lock-up, 4 sweeps)
      6    3.7e-08    5.6e-09    5.6e-09
      7    4.4e-08    1.4e-09    4.1e-10
      8    4.0e-08    8.3e-10    2.5e-10

and with its energy books and event checks the method runs slower than the generated
dop853 step, not faster: 8 pairs each, medians 0.70x (6 nodes, 4 sweeps), 0.58x (7, 4) and
0.49x (8, 4; the only setting within 1e-9 rad/s, 27x real time). An earlier prototype of
this study, without events and energy books and over the first 0.1 s only (3.9e-10 rad/s
with 6 nodes and 3 sweeps), had measured 1.3-2.4x in loop form and 3.3-3.8x as
straight-line code; over the whole engagement at the accuracy target the route does not
reach 300x.

    source scripts/env.sh && python benchmarks/study_exponential_collocation.py   # about 30 s
"""
import argparse
import os
import time

# scipy's expm of the augmented matrices runs on OpenBLAS threads, which spin on the
# second core after each call and slowed the timed runs at random: one thread
os.environ.setdefault('OPENBLAS_NUM_THREADS', '1')

import numpy as np  # noqa: E402  (after the thread setting)

import collocation_method  # noqa: E402
from bench_dynamics import DURATION_S, LOADS, T_ENDS, TEMPS, reference_disc_speed  # noqa: E402
from clutch_dynamics import kernel  # noqa: E402
from clutch_dynamics.simulator import DrivelineSimulator  # noqa: E402

PERIOD_S = 1e-3


def simulator():
    return DrivelineSimulator.from_config(lining='new')


def collocation_run(nodes, sweeps):
    """(wall time [s], records, simulator) of the scenario by collocation steps of 1 ms."""
    sim = simulator()
    n = len(sim.names)
    method = collocation_method.build(sim, PERIOD_S, nodes, sweeps)
    scratch = collocation_method.make_scratch(method, n)
    records = np.empty((T_ENDS.size, kernel.record_width(n)))
    demands = np.full(T_ENDS.size, sim.model.u[kernel.U_ENGINE_DEMAND])
    brakes = np.zeros(T_ENDS.size)
    start = time.perf_counter()
    collocation_method.run_periods(sim.q, sim.v, sim.w, sim.state, 0.0, T_ENDS, LOADS, TEMPS,
                                   demands, brakes, sim.model, sim._work, sim._buf, sim._wbuf,
                                   records, method, scratch)
    return time.perf_counter() - start, records, sim


def dop853_run():
    sim = DrivelineSimulator.from_config(lining='new', integration_method='dop853',
                                         step_s=PERIOD_S / 6)
    start = time.perf_counter()
    records = sim.run(T_ENDS, LOADS, TEMPS)
    return time.perf_counter() - start, records, sim


def disc_speeds(records, sim):
    return records[:, kernel.R_SCALARS + len(sim.names) + sim.names.index('clutch_disc')]


def energy_residual(records, sim):
    """Kinetic + potential energy gained minus the net work booked [J], at the end."""
    r, first = records[-1], simulator().record()
    stored = (r[kernel.R_KINETIC] + r[kernel.R_POTENTIAL]
              - first[kernel.R_KINETIC] - first[kernel.R_POTENTIAL])
    return stored - (r[kernel.R_W_ENGINE] - r[kernel.R_W_DAMPING] - r[kernel.R_W_FRICTION]
                     - r[kernel.R_W_ROAD])


def check_split(sim, method, clamp_load=3000.0, temperature=20.0):
    """A y + N(y) equals kernel.rhs in every mode, and the locked torque from the check row
    and N's part equals kernel.locked_torque: the method integrates the kernel's model."""
    model, n = sim.model, len(sim.names)
    i1, i2 = model.ip[kernel.I_DRIVING], model.ip[kernel.I_DRIVEN]
    y = np.concatenate([sim.q + 0.01 * np.arange(n), sim.v + 0.5])
    y[n + i2] -= 30.0
    for mode in (kernel.OPEN, kernel.SLIP_FWD, kernel.SLIP_BWD, kernel.LOCKED):
        state = y.copy()
        if mode == kernel.LOCKED:
            state[n + i2] = state[n + i1]
        elif mode == kernel.SLIP_BWD:
            state[n + i2] += 60.0
        q, v = state[:n].copy(), state[n:].copy()
        acceleration, out = np.empty(n), np.empty(kernel.N_OUT)
        kernel.rhs(q, v, mode, clamp_load, temperature, model, acceleration, out)
        split = collocation_method.linear_part(sim, mode == kernel.LOCKED) @ state
        torques, extra = np.empty(method.forced.size), np.empty(collocation_method.N_EXTRA)
        collocation_method.nonlinear(state[method.inputs], mode, clamp_load, temperature, model,
                                     method, torques, extra)
        split[n + method.forced] += torques
        full = np.concatenate([v, acceleration])
        if not np.allclose(split, full, rtol=1e-12, atol=1e-9 * np.max(np.abs(full))):
            raise SystemExit(f'A y + N(y) differs from kernel.rhs in mode {mode}')
        if mode == kernel.LOCKED:
            locked = collocation_method.check_rows(sim)[0] @ state + extra[collocation_method.E_LOCKED]
            need = kernel.locked_torque(q, v, clamp_load, temperature, model, sim._work)
            if not np.isclose(locked, need, rtol=1e-12, atol=1e-9):
                raise SystemExit(f'locked torque {locked} N m, the kernel says {need} N m')


def main():
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('--nodes', type=int, nargs='+', default=[6, 7, 8],
                        help='Gauss nodes per 1 ms step (default 6 7 8)')
    parser.add_argument('--sweeps', type=int, nargs='+', default=[3, 4],
                        help='fixed-point sweeps per step from the predictor (default 3 4)')
    parser.add_argument('--pairs', type=int, default=8, help='timed pairs per setting (default 8)')
    options = parser.parse_args()
    _, _, sim = collocation_run(options.nodes[0], options.sweeps[0])   # compiled, loaded
    check_split(sim, collocation_method.build(sim, PERIOD_S, options.nodes[0], 1))
    dop853_run()
    print(f'scenario: {DURATION_S} s, the Fig. 2 engagement then 10 kN held, new lining; '
          'reference solve_ivp DOP853 rtol = atol = 1e-13 ...', flush=True)
    truth, _ = reference_disc_speed(1e-13)
    _, records, sim = dop853_run()
    lock = int(np.argmax(records[:, kernel.R_MODE] == kernel.LOCKED))
    print(f'kernel dop853 at 1/6 ms: max |d omega_disc| {np.max(np.abs(disc_speeds(records, sim) - truth)):.2e} '
          f'rad/s, energy residual {energy_residual(records, sim):.1e} J; locked from period {lock}')
    print(f'{"nodes":>5} {"sweeps":>6} {"max |d omega_disc| [rad/s]":>27} {"to lock-up":>11} '
          f'{"energy residual [J]":>20} {"RK steps":>9} {"speed vs dop853 (median)":>25} '
          f'{"x real time":>12}')
    for nodes in options.nodes:
        for sweeps in options.sweeps:
            _, records, sim = collocation_run(nodes, sweeps)
            error = np.abs(disc_speeds(records, sim) - truth)
            ratios, walls = [], []
            for _ in range(options.pairs):
                wall = collocation_run(nodes, sweeps)[0]
                ratios.append(dop853_run()[0] / wall)
                walls.append(wall)
            print(f'{nodes:>5} {sweeps:>6} {np.max(error):>27.2e} {np.max(error[:lock]):>11.2e} '
                  f'{energy_residual(records, sim):>20.1e} {sim.rk_steps:>9} '
                  f'{f"{min(ratios):.2f}-{max(ratios):.2f}x ({np.median(ratios):.2f}x)":>25} '
                  f'{DURATION_S / np.median(walls):>12.0f}', flush=True)


if __name__ == '__main__':
    main()
