"""inspect report BAG: the engagement metrics (definitions in clutch_bag.engagement)."""
import json
import sys

from clutch_bag import cli_args, engagement
from clutch_dynamics import engagement_metrics

HELP = 'engagement report: lock-up, stick-slip, judder index, temperatures, energy'
DESCRIPTION = f"""Engagement report of a clutch-hil bag (time = header stamps [s]).

lock-up time(s): stamps where ClutchContact.state becomes LOCKED from SLIPPING_*.
stick_slip_transitions: state changes between LOCKED and SLIPPING_* (both directions).
judder index [rad/s^2]: RMS of the clutch_disc angular acceleration band-passed to
  {engagement_metrics.JUDDER_BAND_HZ[0]:g}-{engagement_metrics.JUDDER_BAND_HZ[1]:g} Hz (4th-order Butterworth, zero phase)
  over the {engagement_metrics.JUDDER_WINDOW_S:g} s before the final lock-up (end of bag if never locked).
temperatures [degC]: peak and final bulk temperature of disc, flywheel, pressure plate.
energy [J]: friction work (ClutchContact) vs heat generated = stored + convected +
  conducted out (ClutchTemperatures); residual = generated - the three.
final_vehicle_speed_m_s: DrivelineState.vehicle_speed of the last message."""


def add_arguments(parser):
    cli_args.add_bag_argument(parser)
    parser.add_argument('--json', action='store_true', help='print the report as JSON')
    cli_args.add_namespace_argument(parser)
    cli_args.add_progress_argument(parser)


def print_reports(bags, args):
    series = [engagement.collect(bag, progress=args.progress, namespace=args.namespace) for bag in bags]
    reports = [engagement_metrics.report(s) for s in series]
    for bag, s in zip(bags, series):
        for note in s.skipped:
            print(f'warning: {bag}: {note}', file=sys.stderr)
    if args.json:
        print(json.dumps(reports[0] if len(reports) == 1 else
                         {str(b): r for b, r in zip(bags, reports)}, indent=2))
    else:
        print(engagement_metrics.format_reports(reports, [b.name for b in bags]))
    return series


def main(*, args):
    print_reports([args.bag], args)
    return 0
