"""The paper's thermal scenarios on the coupled model, next to the paper's numbers.

    ros2 run clutch_bringup paper_scenarios [--cycles 20] [--calibrate]

Fig. 7 (single engagement): the Fig. 2 reconstruction (shipped profile gkinis2019_fig2:
Table A1's loads over 0.5 s, then 10 kN held), 1 s of coupled simulation; each body's
temperature at the end of the 0.5 s engagement and at 1 s.

Fig. 8 (consecutive engagements): the shipped profile gkinis2019_fig8_consecutive, an
experiment written as data (its cycle: take-off, hold, release with the throttle closed
and the brake on, the vehicle stopped and the engine back at idle; the profile's header
says why), run by coupled.simulate like any profile and through the nodes alike. The
peak temperatures of the series and its end are reported.
With --calibrate, the lining's share of the interface heat (otherwise the effusivity rule)
is CALIBRATED so that the single engagement reaches the paper's 22.4 degC (new) /
21.3 degC (worn), and the series is repeated with it.
"""
import argparse
import sys

import numpy as np

from clutch_bringup.coupled import profile_driver_inputs, profile_loads, simulate
from clutch_driver_input.profiles import load_profile, shipped
from clutch_thermal.network import ThermalNetwork

PERIOD_NS = 1_000_000
#: the paper's scenarios couple the thermal network every period (the nodes: every 10 ms)
PAPER_COUPLING_PERIODS = 1
ENGAGEMENT_S, COUPLED_S = 0.5, 1.0
SERIES_PROFILE = 'gkinis2019_fig8_consecutive'
SERIES_CYCLES = 20              # the engagements of the shipped series
PAPER_SINGLE_C = {'new': 22.4, 'worn': 21.3}
PAPER_SERIES_C = {'new': {'disc': 'just below 60', 'pressure plate': 55.0, 'flywheel': 45.0},
                  'worn': {'disc': 50.0}}


def engagement_loads():
    profile = load_profile(shipped('gkinis2019_fig2'))
    return profile_loads(profile, int(round(COUPLED_S * 1e9 / PERIOD_NS)), PERIOD_NS)


def single_engagement(lining, loads=None, **thermal_overrides):
    """CoupledResult of one take-off (Fig. 7)."""
    return simulate(engagement_loads() if loads is None else loads, lining=lining,
                    period_ns=PERIOD_NS, coupling_periods=PAPER_COUPLING_PERIODS,
                    thermal_overrides=thermal_overrides)


def temperatures_at(result, t_s):
    k = int(round(t_s * 1e9 / PERIOD_NS))
    return result.thermal[k, :3]


def calibrate_lining_share(lining, target_C, loads):
    """Lining heat share making the disc reach target_C at the end of the engagement
    (bisection on the monotonic share); None if even a share of 1 falls short."""
    def disc_at_end(share):
        return temperatures_at(single_engagement(lining, loads, heat_partition_to_lining=share),
                               ENGAGEMENT_S)[0]
    low, high = 0.0, 1.0
    if disc_at_end(high) < target_C:
        return None
    for _ in range(30):
        mid = 0.5 * (low + high)
        low, high = (mid, high) if disc_at_end(mid) < target_C else (low, mid)
    return 0.5 * (low + high)


def consecutive_series(lining, cycles=20, **thermal_overrides):
    """Fig. 8 (module doc): the CoupledResult of the first `cycles` cycles of the shipped
    consecutive-engagement profile."""
    profile = load_profile(shipped(SERIES_PROFILE))
    periods = int(round(cycles * series_cycle_s(profile) * 1e9 / PERIOD_NS))
    return simulate(profile_loads(profile, periods, PERIOD_NS),
                    **profile_driver_inputs(profile, periods, PERIOD_NS), lining=lining,
                    period_ns=PERIOD_NS, coupling_periods=PAPER_COUPLING_PERIODS,
                    thermal_overrides=thermal_overrides)


def series_cycle_s(profile):
    """The cycle period [s] of a repeated profile (its duration over the shipped count)."""
    return profile.duration / SERIES_CYCLES


def report(cycles=20, calibrate=False, out=sys.stdout):
    loads = engagement_loads()
    print('Fig. 7, single engagement (coupled model, Fig. 2 reconstruction):', file=out)
    shares = {}
    for lining in ('new', 'worn'):
        r = single_engagement(lining, loads)
        at_end, at_1s = temperatures_at(r, ENGAGEMENT_S), temperatures_at(r, COUPLED_S)
        share = ThermalNetwork.from_config(lining=lining).lining_share
        print(f'  {lining:4s}: at 0.5 s disc {at_end[0]:.2f}, flywheel {at_end[1]:.2f}, pressure plate '
              f'{at_end[2]:.2f} degC; at 1 s disc {at_1s[0]:.2f} degC (paper: disc {PAPER_SINGLE_C[lining]} '
              f'degC); friction heat {r.thermal[-1, 3]:.0f} J, lining heat share {share:.4f} (effusivity)',
              file=out)
        if calibrate:
            shares[lining] = calibrate_lining_share(lining, PAPER_SINGLE_C[lining], loads)
            text = 'unreachable' if shares[lining] is None else f'{shares[lining]:.4f}'
            print(f'        CALIBRATED lining share fitted to the paper\'s {PAPER_SINGLE_C[lining]} degC: '
                  f'{text}', file=out)
    print(f'\nFig. 8, {cycles} consecutive engagements of {SERIES_PROFILE} (module doc):', file=out)
    variants = [('effusivity', {})]
    if calibrate:
        variants.append(('calibrated', shares))
    for label, chosen in variants:
        for lining in ('new', 'worn'):
            extra = {} if lining not in chosen or chosen[lining] is None else \
                {'heat_partition_to_lining': chosen[lining]}
            r = consecutive_series(lining, cycles, **extra)
            peak, final = r.thermal[:, :3].max(axis=0), r.thermal[-1, :3]
            print(f'  {label:10s} {lining:4s}: peak disc {peak[0]:.1f}, flywheel {peak[1]:.1f}, '
                  f'pressure plate {peak[2]:.1f} degC; after the series disc {final[0]:.1f} degC; '
                  f'friction heat {r.thermal[-1, 3] / 1e3:.1f} kJ (paper: {PAPER_SERIES_C[lining]})',
                  file=out)


def main(argv=None):
    parser = argparse.ArgumentParser(prog='paper_scenarios',
                                     description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('--cycles', type=int, default=SERIES_CYCLES,
                        help=f'engagements of the series to run (1..{SERIES_CYCLES}, default all)')
    parser.add_argument('--calibrate', action='store_true',
                        help='also fit the lining heat share to the paper\'s Fig. 7 temperatures')
    args = parser.parse_args(argv)
    if not 1 <= args.cycles <= SERIES_CYCLES:
        parser.error(f'--cycles must be within 1..{SERIES_CYCLES}')
    report(args.cycles, args.calibrate)
    return 0


if __name__ == '__main__':
    sys.exit(main())
