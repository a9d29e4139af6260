"""Benchmark of the offline coupled model: the consecutive-engagement series of Fig. 8
(the shipped gkinis2019_fig8_consecutive profile: 20 cycles of 4 s, clutch, engine demand
and brake, every period dynamics + thermal; clutch_bringup.paper_scenarios) and the single
2 s engagement coupled every period and every 10 ms (the nodes' default), real-time factors
of the compiled coupled loop (coupled.simulate's default) and of the Python path
(compiled=False, a round per period), interleaved.

    source scripts/env.sh && python benchmarks/bench_coupled.py
"""
import time

from clutch_bringup import paper_scenarios as ps
from clutch_bringup.coupled import profile_driver_inputs, profile_loads, simulate
from clutch_driver_input.profiles import load_profile, shipped

PERIOD_NS = 1_000_000


def best_of(repeats, fn):
    best = float('inf')
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - start)
    return best


def main():
    profile = load_profile(shipped(ps.SERIES_PROFILE))
    cycles = ps.SERIES_CYCLES
    simulated_s = cycles * ps.series_cycle_s(profile)
    periods = int(round(simulated_s * 1e9 / PERIOD_NS))
    series = dict(clamp_loads_N=profile_loads(profile, periods, PERIOD_NS),
                  **profile_driver_inputs(profile, periods, PERIOD_NS), lining='new',
                  coupling_periods=ps.PAPER_COUPLING_PERIODS)      # the README's figure: every period
    two_s = profile_loads(load_profile(shipped('gkinis2019_fig2')), 2000, PERIOD_NS)
    for compiled in (True, False):                        # compile / load the numba caches
        simulate(two_s[:100], compiled=compiled)
    for compiled in (True, False):
        path = 'compiled loop' if compiled else 'Python path'
        wall = best_of(3 if compiled else 1, lambda: simulate(**series, compiled=compiled))
        print(f'{path}: Fig. 8 series: {cycles} cycles, {simulated_s:.0f} s simulated in {wall:.2f} s: '
              f'{simulated_s / wall:.1f}x real time', flush=True)
        for coupling in (1, 10):
            wall = best_of(5, lambda: simulate(two_s, lining='new', coupling_periods=coupling,
                                               compiled=compiled))
            print(f'{path}: single engagement, 2 s, thermal coupling every {coupling} period(s): '
                  f'{2.0 / wall:.1f}x real time', flush=True)


if __name__ == '__main__':
    main()
