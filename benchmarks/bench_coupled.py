"""Benchmark of the offline coupled model: the consecutive-engagement series of Fig. 8
(the shipped gkinis2019_fig8_consecutive profile: 20 cycles of 4 s, clutch, engine demand
and brake, every period dynamics + thermal; clutch_bringup.paper_scenarios) and the single
2 s engagement coupled every period and every 10 ms (the nodes' default), real-time factors.

    source scripts/env.sh && python benchmarks/bench_coupled.py
"""
import time

from clutch_bringup import paper_scenarios as ps
from clutch_bringup.coupled import profile_loads, simulate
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
    ps.consecutive_series('new', 1)                       # compile / load the numba cache
    cycles = ps.SERIES_CYCLES
    simulated_s = cycles * ps.series_cycle_s(load_profile(shipped(ps.SERIES_PROFILE)))
    wall = best_of(3, lambda: ps.consecutive_series('new', cycles))
    print(f'Fig. 8 series: {cycles} cycles, {simulated_s:.0f} s simulated in {wall:.2f} s: '
          f'{simulated_s / wall:.1f}x real time')
    two_s = profile_loads(load_profile(shipped('gkinis2019_fig2')), 2000, PERIOD_NS)
    for periods in (1, 10):
        wall = best_of(5, lambda: simulate(two_s, lining='new', coupling_periods=periods))
        print(f'single engagement, 2 s, thermal coupling every {periods} period(s): '
              f'{2.0 / wall:.1f}x real time')


if __name__ == '__main__':
    main()
