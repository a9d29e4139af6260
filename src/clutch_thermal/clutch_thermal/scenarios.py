"""The paper's thermal scenarios (Gkinis et al. 2019, Figs. 7 and 8) on the thermal network
alone, driven by a SYNTHETIC friction-power history, and a report next to the paper's numbers.

    python -m clutch_thermal.scenarios [--cycle-s 5] [--max-engagements 400]

Synthetic history (clearly not the coupled model; the coupled report belongs to
clutch_bringup.coupled, which composes the dynamics and this network):
  engage   the clutch slips for ``slip_s`` with the frictional power decaying linearly to
           zero (disc speed rising linearly from 0 to the flywheel speed), total heat
           ``heat_J`` per engagement;
  hold     locked until ``engagement_s`` (0.5 s, the paper's engagement time);
  release, re-synchronise, cool: no frictional heat until the end of the cycle
           ``cycle_s``, all parts turning at the flywheel speed (assumption: the driver
           releases, the gear is changed and the disc re-synchronised without slip).
Defaults: heat per engagement and lock-up time of the straightforward coupled reading
(DrivelineSimulator with Table A1 loads spread over 0.5 s, coupled to this network with the
one-period lag): 3015 J (new) / 3199 J (worn), lock-up at about 0.3 s, idle 100 rad/s.
"""
import argparse

from clutch_thermal.network import ThermalNetwork

PAPER = {'single': {'new': 22.4, 'worn': 21.3},
         'series': {'new': {'disc': 'just below 60', 'pressure plate': 55.0, 'flywheel': 45.0},
                    'worn': {'disc': 50.0}}}
COUPLED_HEAT_J = {'new': 3015.0, 'worn': 3199.0}
SLIP_PERIOD_S, COOL_PERIOD_S = 1e-3, 1e-2


def run_cycle(network, heat_J, slip_s=0.3, engagement_s=0.5, cycle_s=5.0, speed_rad_s=100.0):
    """One engage-hold-release-cool cycle from network.t; returns the sample at the end of
    the engagement (the paper's Fig. 7 instant) and at the end of the cycle."""
    t0, work0 = network.t, network.friction_work
    slip_periods = round(slip_s / SLIP_PERIOD_S)
    work = work0
    for j in range(1, slip_periods + 1):
        # linear power decay P(t) = 2 Q / t_s (1 - t / t_s): exact heat of each period
        b = j / slip_periods
        work = work0 + heat_J * (2 * b - b * b)
        network.advance(t0 + j * SLIP_PERIOD_S, work, speed_rad_s, speed_rad_s * b)
    engaged = network.advance(t0 + engagement_s, work, speed_rad_s, speed_rad_s)
    steps = round((cycle_s - engagement_s) / COOL_PERIOD_S)
    for j in range(1, steps + 1):
        end = network.advance(t0 + engagement_s + j * COOL_PERIOD_S, work, speed_rad_s, speed_rad_s)
    return engaged, end


def single_engagement(lining, heat_J=None, **overrides):
    """Fig. 7: sample at the end of one 0.5 s engagement."""
    network = ThermalNetwork.from_config(lining=lining, **overrides)
    engaged, _ = run_cycle(network, COUPLED_HEAT_J[lining] if heat_J is None else heat_J, cycle_s=0.5 + COOL_PERIOD_S)
    return engaged


def calibrate_lining_share(lining, target_disc_C, heat_J=None):
    """Heat partition to the lining that makes the single engagement end at target_disc_C
    (bisection; monotonic in the share). Returns None if even share 1 falls short."""
    low, high = 0.0, 1.0
    if single_engagement(lining, heat_J, heat_partition_to_lining=high).disc_temperature < target_disc_C:
        return None
    for _ in range(40):
        mid = 0.5 * (low + high)
        if single_engagement(lining, heat_J, heat_partition_to_lining=mid).disc_temperature < target_disc_C:
            low = mid
        else:
            high = mid
    return 0.5 * (low + high)


def consecutive_series(lining, disc_target_C=58.0, max_engagements=400, cycle_s=5.0, heat_J=None, **overrides):
    """Fig. 8: repeat cycles until the disc ends an engagement at disc_target_C (or
    max_engagements); returns (engagements, sample at the end of the last engagement)."""
    network = ThermalNetwork.from_config(lining=lining, **overrides)
    heat = COUPLED_HEAT_J[lining] if heat_J is None else heat_J
    for n in range(1, max_engagements + 1):
        engaged, _ = run_cycle(network, heat, cycle_s=cycle_s)
        if engaged.disc_temperature >= disc_target_C:
            break
    return n, engaged


def report(cycle_s=5.0, max_engagements=400):
    """Print the scenarios next to the paper's numbers."""
    print('SYNTHETIC friction-power history (see module docstring), thermal network alone.')
    print(f'Heat per engagement: new {COUPLED_HEAT_J["new"]:.0f} J, worn {COUPLED_HEAT_J["worn"]:.0f} J '
          '(straightforward coupled reading).\n')
    print('Fig. 7, single engagement (end of the 0.5 s engagement):')
    shares = {}
    for lining in ('new', 'worn'):
        s = single_engagement(lining)
        shares[lining] = calibrate_lining_share(lining, PAPER['single'][lining])
        calibrated = 'unreachable' if shares[lining] is None else f'{shares[lining]:.4f}'
        print(f'  {lining:4s}: disc {s.disc_temperature:.2f} degC (paper {PAPER["single"][lining]}), '
              f'pressure plate {s.pressure_plate_temperature:.2f}, flywheel {s.flywheel_temperature:.2f} degC; '
              f'lining heat share {ThermalNetwork.from_config(lining=lining).lining_share:.4f} (effusivity), '
              f'CALIBRATED to the paper\'s {PAPER["single"][lining]} degC: {calibrated}')
    print(f'\nFig. 8, consecutive engagements (cycle {cycle_s} s: engage 0.5 s, release, re-sync, cool): '
          'the new lining repeated until it ends an engagement at 58 degC, the worn one the same number of times:')
    for label in ('effusivity', 'calibrated'):
        extra = {lining: ({} if label == 'effusivity' else {'heat_partition_to_lining': shares[lining]})
                 for lining in ('new', 'worn')}
        n, new = consecutive_series('new', max_engagements=max_engagements, cycle_s=cycle_s, **extra['new'])
        _, worn = consecutive_series('worn', disc_target_C=float('inf'), max_engagements=n, cycle_s=cycle_s,
                                     **extra['worn'])
        for lining, s in (('new', new), ('worn', worn)):
            print(f'  {label:10s} {lining:4s}: {n:3d} engagements -> disc {s.disc_temperature:.1f}, '
                  f'pressure plate {s.pressure_plate_temperature:.1f}, flywheel {s.flywheel_temperature:.1f} degC '
                  f'(paper: {PAPER["series"][lining]})')


def main(argv=None):
    parser = argparse.ArgumentParser(prog='python -m clutch_thermal.scenarios', description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('--cycle-s', type=float, default=5.0, help='engagement cycle period [s] (default 5)')
    parser.add_argument('--max-engagements', type=int, default=400, help='series length cap (default 400)')
    args = parser.parse_args(argv)
    report(args.cycle_s, args.max_engagements)


if __name__ == '__main__':
    main()
