"""inspect csv BAG --topic T --fields F1,F2: chosen fields of one topic to CSV."""
import sys

from clutch_bag import cli_args, csv_export

HELP = 'chosen fields of one topic to CSV (stdout or --output)'


def add_arguments(parser):
    cli_args.add_bag_argument(parser)
    parser.add_argument('--topic', required=True, help='topic name, e.g. driveline_state')
    parser.add_argument('--fields', required=True, type=cli_args.field_list,
                        help='comma-separated field paths, e.g. '
                             'angular_velocity[2],angular_velocity[clutch_disc],vehicle_speed')
    parser.add_argument('-o', '--output', help='CSV file to write (default: stdout)')
    cli_args.add_progress_argument(parser)


def main(*, args):
    out = open(args.output, 'w', newline='', encoding='utf-8') if args.output else sys.stdout
    try:
        rows, skipped = csv_export.export(args.bag, args.topic, args.fields, out,
                                          progress=args.progress)
    finally:
        if args.output:
            out.close()
    print(f'{rows} rows' + (f'; warning: {skipped}' if skipped else ''), file=sys.stderr)
    return 0
