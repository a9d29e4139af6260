"""Benchmark of the pure thermal network: microseconds per advance() of a 1 ms period and the
real-time factor of the thermal model alone over a long consecutive-engagement series.

    source scripts/env.sh && python benchmarks/bench_thermal.py [--engagements N]

The series: 10 s cycles of an 8 kJ take-off (linear slip decay over 0.5 s) then locked
running; speeds change every period (worst case for the speed-dependent convection).
"""
import argparse
import time

from clutch_thermal.network import ThermalNetwork

PERIOD_S = 1e-3


def series(engagements, cycle_s=10.0, slip_s=0.5, heat_J=8000.0, engine_rad_s=100.0):
    """(t_end, friction work, flywheel speed, disc speed) per period: each cycle slips for
    slip_s with a linear power decay (heat_J per engagement), then runs locked."""
    periods_per_cycle = round(cycle_s / PERIOD_S)
    slip_periods = round(slip_s / PERIOD_S)
    work, k = 0.0, 0
    for _ in range(engagements):
        for j in range(periods_per_cycle):
            k += 1
            if j < slip_periods:
                work += 2.0 * heat_J / slip_s * (1.0 - (j + 1) / slip_periods) * PERIOD_S
                disc = engine_rad_s * (j + 1) / slip_periods
            else:
                disc = engine_rad_s + 1e-3 * (j % 7)       # locked, small oscillation
            yield k * PERIOD_S, work, engine_rad_s + 1e-3 * (j % 5), disc


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('--engagements', type=int, default=30, help='cycles of 10 s (default 30)')
    args = parser.parse_args()
    inputs = list(series(args.engagements))
    for lining in ('new', 'worn'):
        network = ThermalNetwork.from_config(lining=lining)
        advance = network.advance
        start = time.perf_counter()
        for t_end, work, flywheel, disc in inputs:
            sample = advance(t_end, work, flywheel, disc)
        elapsed = time.perf_counter() - start
        simulated = inputs[-1][0]
        print(f'{lining:4s}: {len(inputs)} periods of 1 ms, {elapsed * 1e6 / len(inputs):.2f} us per advance(), '
              f'real-time factor {simulated / elapsed:.0f}x (thermal model alone); '
              f'final disc/flywheel/pressure plate {sample.disc_temperature:.2f}/'
              f'{sample.flywheel_temperature:.2f}/{sample.pressure_plate_temperature:.2f} degC')


if __name__ == '__main__':
    main()
