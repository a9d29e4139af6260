"""Benchmark of the offline coupled model (issue 3): the consecutive-engagement series of
Fig. 8 (20 cycles of 2 s: 1 s coupled dynamics + thermal, 1 s thermal-only cool-down; see
clutch_bringup.paper_scenarios) and the single 2 s engagement, real-time factors.

    source scripts/env.sh && python benchmarks/bench_coupled.py
"""
import time

from clutch_bringup import paper_scenarios as ps
from clutch_bringup.coupled import profile_loads, simulate
from clutch_driver_input.profiles import load_profile, shipped


def best_of(repeats, fn):
    best = float('inf')
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - start)
    return best


def main():
    loads = ps.engagement_loads()
    ps.consecutive_series('new', 1, loads=loads)          # compile / load the numba cache
    cycles, cycle_s = 20, 2.0
    wall = best_of(3, lambda: ps.consecutive_series('new', cycles, cycle_s, loads))
    print(f'Fig. 8 series: {cycles} x {cycle_s} s = {cycles * cycle_s:.0f} s simulated in '
          f'{wall:.2f} s: {cycles * cycle_s / wall:.1f}x real time')
    two_s = profile_loads(load_profile(shipped('gkinis2019_fig2')), 2000)
    wall = best_of(5, lambda: simulate(two_s, lining='new'))
    print(f'single engagement, 2 s coupled (every period dynamics + thermal): '
          f'{2.0 / wall:.1f}x real time')


if __name__ == '__main__':
    main()
