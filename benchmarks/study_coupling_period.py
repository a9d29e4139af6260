"""Study: what the thermal coupling period changes in the paper's engagement.

The dynamics node holds the lining temperature over blocks of thermal_coupling_period_s
(a whole number of 1 ms periods) and the thermal node answers once per block; 1 period is
the tightest coupling. This runs the offline coupled simulation (the same rule the nodes
follow, bit for bit in lockstep) of engagement_new and engagement_worn for each period and
prints the engagement metrics of `inspect report`, with their change from one period.

Run:  source scripts/env.sh
      python benchmarks/study_coupling_period.py [--periods-ms 1 10 50] [--duration 1.0]
"""
import argparse
import time

from clutch_bringup import coupled, coupled_metrics
from clutch_bringup import scenario as scn

METRICS = (('final_lockup_s', 'lock-up [s]', '{:.4f}'),
           ('stick_slip_transitions', 'stick-slip', '{:d}'),
           ('judder_index_rad_s2', 'judder [rad/s2]', '{:.2f}'),
           ('peak_disc_temperature_C', 'disc peak [degC]', '{:.3f}'),
           ('peak_flywheel_temperature_C', 'flywheel peak [degC]', '{:.3f}'),
           ('peak_pressure_plate_temperature_C', 'plate peak [degC]', '{:.3f}'),
           ('friction_work_J', 'friction work [J]', '{:.1f}'),
           ('energy_balance_residual_J', 'residual [J]', '{:.2e}'))


def run(lining, coupling_ms, duration_s):
    s = scn.load_scenario(f'engagement_{lining}', duration_s=duration_s)
    arguments = scn.simulate_arguments(s)
    arguments['coupling_periods'] = round(coupling_ms * 1e6 / s.period_ns)
    start = time.perf_counter()
    result = coupled.simulate(scn.clamp_loads(s), **scn.driver_inputs(s), **arguments)
    return coupled_metrics.report(result), time.perf_counter() - start


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('--periods-ms', type=float, nargs='+', default=[1.0, 10.0, 50.0])
    parser.add_argument('--duration', type=float, default=1.0, help='simulated time [s]')
    options = parser.parse_args()
    for lining in ('new', 'worn'):
        print(f'\nengagement_{lining} ({options.duration:g} s)')
        print(f"{'coupling':>10} " + ' '.join(f'{label:>21}' for _, label, _ in METRICS) + f"{'wall [s]':>10}")
        reference = None
        for coupling_ms in options.periods_ms:
            metrics, wall = run(lining, coupling_ms, options.duration)
            reference = reference or metrics
            cells = []
            for key, _, fmt in METRICS:
                value, base = metrics[key], reference[key]
                text = 'none' if value is None else fmt.format(value)
                if value is not None and base is not None and metrics is not reference \
                        and key != 'energy_balance_residual_J':
                    text += f' ({value - base:+.3g})'
                cells.append(f'{text:>21}')
            print(f'{coupling_ms:>8g}ms ' + ' '.join(cells) + f'{wall:>10.2f}')


if __name__ == '__main__':
    main()
