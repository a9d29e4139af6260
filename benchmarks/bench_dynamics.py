"""Benchmark of the offline driveline model (issue 2): prints, in one run,
steps/s, real-time factor and max disc-speed error against a tight-tolerance reference
for the fixed-step methods, and the speed ratio against scipy's solve_ivp on the same
model at equal accuracy.

Rows: each method and step with the step generated for the topology (kernel_codegen), and
the default also with the generic kernel; dop853 at 1/6 ms is 1.3x inside its stability
limit (220 us) and not the default.

Scenario: 2 s, the Fig. 2 reconstruction (Table A1 loads over 0.5 s, then 10 kN held:
engagement then locked drive), new lining, 20 degC, 1 ms input periods.

    source scripts/env.sh && python benchmarks/bench_dynamics.py
"""
import time

import numpy as np

from clutch_dynamics.reference import ReferenceSolver
from clutch_dynamics.simulator import DrivelineSimulator

DURATION_S, PERIOD_NS = 2.0, 1_000_000
PERIODS = int(DURATION_S * 1e9 / PERIOD_NS)
T_ENDS = np.arange(1, PERIODS + 1) * PERIOD_NS / 1e9
LOADS = np.interp(np.arange(PERIODS) * PERIOD_NS / 1e9, np.linspace(0, 0.5, 7),
                  [400, 900, 2250, 3750, 5000, 7000, 10000.0])
TEMPS = np.full(PERIODS, 20.0)


def reference_disc_speed(rtol, topology=None):
    sim = DrivelineSimulator.from_config(topology, lining='new')
    ref = ReferenceSolver(sim, rtol=rtol, atol=rtol)
    disc = 2 * len(sim.names) // 2 + sim.names.index('clutch_disc')
    out = np.empty(PERIODS)
    start = time.perf_counter()
    for k in range(PERIODS):
        out[k] = ref.advance(T_ENDS[k], LOADS[k], 20.0)[disc]
    return out, time.perf_counter() - start


def fixed_step(method, step, generated=True, repeats=5, topology=None):
    best, records, steps = np.inf, None, 0
    for _ in range(repeats):
        sim = DrivelineSimulator.from_config(topology, lining='new', integration_method=method,
                                             step_s=step, generated_step=generated)
        start = time.perf_counter()
        records = sim.run(T_ENDS, LOADS, TEMPS)
        best = min(best, time.perf_counter() - start)
        steps = sim.rk_steps
    disc = np.array([sim.sample_from_record(r).disc_speed for r in records])
    return disc, best, steps


def main():
    for generated in (False, True):                                        # compile / load cache
        DrivelineSimulator.from_config(generated_step=generated).run(T_ENDS[:2], LOADS[:2], TEMPS[:2])
    print(f'scenario: {DURATION_S} s (0.5 s engagement, then locked), new lining, one core')
    print('reference: solve_ivp DOP853 rtol = atol = 1e-13 ...', flush=True)
    truth, t_truth = reference_disc_speed(1e-13)
    print(f'  took {t_truth:.1f} s ({DURATION_S / t_truth:.2f}x real time)')
    print(f'{"method":>8} {"step [us]":>9} {"kernel":>9} {"steps/s":>12} {"x real time":>12} '
          f'{"max |d omega_disc| [rad/s]":>27}')
    results = {}
    for method, step, generated in (('rk4', 1e-5, True), ('rk4', 5e-5, True),
                                    ('dop853', 1e-4, False), ('dop853', 1e-4, True),
                                    ('dop853', 1e-3 / 6, True)):
        disc, wall, steps = fixed_step(method, step, generated)
        err = float(np.max(np.abs(disc - truth)))
        results[(method, step, generated)] = (wall, err)
        print(f'{method:>8} {step * 1e6:>9.1f} {"generated" if generated else "generic":>9} '
              f'{steps / wall:>12.3e} {DURATION_S / wall:>12.1f} {err:>27.2e}')
    wall, err = results[('dop853', 1e-4, True)]
    generic_wall = results[('dop853', 1e-4, False)][0]
    rk4_err = results[('rk4', 1e-5, True)][1]
    print(f'default (dop853, 100 us, generated step): {DURATION_S / wall:.1f}x real time, '
          f'{generic_wall / wall:.2f}x the generic kernel, error {err:.1e} rad/s '
          f'{"<=" if err <= rk4_err else ">"} RK4 at 10 us ({rk4_err:.1e})')
    print('solve_ivp (DOP853, adaptive) at equal accuracy:', flush=True)
    for rtol in (1e-8, 1e-9, 1e-10, 1e-11, 1e-12):
        disc, t_ivp = reference_disc_speed(rtol)
        e = float(np.max(np.abs(disc - truth)))
        print(f'  rtol {rtol:.0e}: error {e:.2e} rad/s, {DURATION_S / t_ivp:.2f}x real time', flush=True)
        if e <= err:
            print(f'  => the default is {t_ivp / wall:.0f}x faster than solve_ivp at equal accuracy')
            break
    else:
        print(f'  => solve_ivp never reached {err:.1e} rad/s; at rtol 1e-12 it is '
              f'{t_ivp / wall:.0f}x slower')


if __name__ == '__main__':
    main()
