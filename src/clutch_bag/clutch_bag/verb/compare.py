"""inspect compare A B: two bags side by side in the report and on one set of plots."""
from pathlib import Path

from clutch_bag import cli_args
from clutch_bag.verb.report import print_reports

HELP = 'two bags side by side: report columns and overlaid plots'


def add_arguments(parser):
    cli_args.add_bag_argument(parser, 'bag_a', 'first bag (rosbag2 directory or .mcap)')
    cli_args.add_bag_argument(parser, 'bag_b', 'second bag')
    parser.add_argument('--json', action='store_true', help='print the reports as JSON')
    parser.add_argument('-o', '--output-dir', type=Path, default=None,
                        help='also write the overlaid PNG figures into this directory')
    cli_args.add_namespace_argument(parser)
    cli_args.add_progress_argument(parser)


def main(*, args):
    bags = [args.bag_a, args.bag_b]
    series = print_reports(bags, args)
    if args.output_dir is not None:
        from clutch_bag import plots    # matplotlib: imported by the verbs that draw
        stem = f'{args.bag_a.name}_vs_{args.bag_b.name}'
        for path in plots.plot_all(series, [b.name for b in bags], args.output_dir, stem):
            print(path)
    return 0
