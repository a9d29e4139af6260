"""The paper's thermal scenarios on the coupled model, next to the paper's numbers.

    ros2 run clutch_bringup paper_scenarios [--cycles 20] [--calibrate]

Fig. 7 (single engagement): the Fig. 2 reconstruction (shipped profile gkinis2019_fig2:
Table A1's loads over 0.5 s, then 10 kN held), 1 s of coupled simulation; each body's
temperature at the end of the 0.5 s engagement and at 1 s.

Fig. 8 (consecutive engagements). Cycle (the paper does not define it; the shipped
profile gkinis2019_fig8_consecutive uses the same one): period P = 2 s,
  engage     0 -> 0.5 s   the Fig. 2 ramp, coupled dynamics and thermal;
  hold       0.5 -> 1 s   10 kN, clutch locked, vehicle driving off (coupled);
  release, re-synchronise, cool   1 s -> P: the driver declutches and brakes the vehicle
             to rest, the engine returns to idle: no frictional heat, thermal network
             alone with the flywheel (and pressure plate) at the 100 rad/s idle speed and
             the disc at rest; the next engagement is a fresh take-off (dynamics
             restarted at rest, Section 5's initial state) from the temperatures reached.
With --calibrate, the lining's share of the interface heat (otherwise the effusivity rule)
is CALIBRATED so that the single engagement reaches the paper's 22.4 degC (new) /
21.3 degC (worn), and the series is repeated with it.
"""
import argparse
import sys

import numpy as np

from clutch_bringup.coupled import profile_loads, simulate
from clutch_driver_input.profiles import load_profile, shipped
from clutch_dynamics.simulator import DrivelineSimulator
from clutch_thermal.network import ThermalNetwork

PERIOD_NS = 1_000_000
ENGAGEMENT_S, COUPLED_S = 0.5, 1.0
COOL_STEP_S = 0.01
IDLE_SPEED_RAD_S = 100.0
PAPER_SINGLE_C = {'new': 22.4, 'worn': 21.3}
PAPER_SERIES_C = {'new': {'disc': 'just below 60', 'pressure plate': 55.0, 'flywheel': 45.0},
                  'worn': {'disc': 50.0}}


def engagement_loads():
    profile = load_profile(shipped('gkinis2019_fig2'))
    return profile_loads(profile, int(round(COUPLED_S * 1e9 / PERIOD_NS)), PERIOD_NS)


def single_engagement(lining, loads=None, **thermal_overrides):
    """CoupledResult of one take-off (Fig. 7)."""
    return simulate(engagement_loads() if loads is None else loads, lining=lining,
                    period_ns=PERIOD_NS, thermal_overrides=thermal_overrides)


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


def consecutive_series(lining, cycles, cycle_s=2.0, loads=None, **thermal_overrides):
    """Fig. 8: temperatures [degC] (disc, flywheel, pressure plate) at the end of each
    engagement's coupled part, shape (cycles, 3), and at the end of the series."""
    loads = engagement_loads() if loads is None else loads
    sim = DrivelineSimulator.from_config(lining=lining)
    net = ThermalNetwork.from_config(lining=lining, **thermal_overrides)
    ends = np.empty((cycles, 3))
    for c in range(cycles):
        t_start = c * cycle_s
        sim.restart(t_start)
        net.restart(t_start, 0.0)
        result = simulate(loads, period_ns=PERIOD_NS, simulator=sim, network=net)
        ends[c] = result.thermal[-1, :3]
        cool_steps = int(round((cycle_s - COUPLED_S) / COOL_STEP_S))
        work = net.friction_work
        for j in range(1, cool_steps + 1):
            net.advance(t_start + COUPLED_S + j * COOL_STEP_S, work, IDLE_SPEED_RAD_S, 0.0)
    return ends, np.array([net.sample().disc_temperature, net.sample().flywheel_temperature,
                           net.sample().pressure_plate_temperature])


def report(cycles=20, cycle_s=2.0, calibrate=False, out=sys.stdout):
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
    print(f'\nFig. 8, {cycles} consecutive engagements, cycle {cycle_s} s (module doc):', file=out)
    variants = [('effusivity', {})]
    if calibrate:
        variants.append(('calibrated', shares))
    for label, chosen in variants:
        for lining in ('new', 'worn'):
            extra = {} if lining not in chosen or chosen[lining] is None else \
                {'heat_partition_to_lining': chosen[lining]}
            ends, final = consecutive_series(lining, cycles, cycle_s, loads, **extra)
            peak = ends.max(axis=0)
            print(f'  {label:10s} {lining:4s}: peak disc {peak[0]:.1f}, flywheel {peak[1]:.1f}, '
                  f'pressure plate {peak[2]:.1f} degC; after the series disc {final[0]:.1f} degC '
                  f'(paper: {PAPER_SERIES_C[lining]})', file=out)


def main(argv=None):
    parser = argparse.ArgumentParser(prog='paper_scenarios',
                                     description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('--cycles', type=int, default=20, help='engagements in the series (default 20)')
    parser.add_argument('--cycle-s', type=float, default=2.0, help='cycle period [s] (default 2)')
    parser.add_argument('--calibrate', action='store_true',
                        help='also fit the lining heat share to the paper\'s Fig. 7 temperatures')
    args = parser.parse_args(argv)
    if args.cycles < 1 or args.cycle_s <= COUPLED_S:
        parser.error(f'--cycles must be >= 1 and --cycle-s > {COUPLED_S} s')
    report(args.cycles, args.cycle_s, args.calibrate)
    return 0


if __name__ == '__main__':
    sys.exit(main())
