"""inspect plot BAG: PNG figures like the paper's Figs. 5-8 (disc motion, temperatures)."""
from pathlib import Path

from clutch_bag import cli_args, engagement

HELP = 'PNG figures: disc displacement, velocity, acceleration; temperatures'


def add_arguments(parser):
    cli_args.add_bag_argument(parser)
    parser.add_argument('-o', '--output-dir', type=Path, default=Path('.'),
                        help='directory for the PNG files (default: current directory)')
    cli_args.add_namespace_argument(parser)
    cli_args.add_progress_argument(parser)


def main(*, args):
    from clutch_bag import plots        # matplotlib: imported by the verbs that draw
    series = engagement.collect(args.bag, progress=args.progress, namespace=args.namespace)
    for path in plots.plot_all([series], [args.bag.name], args.output_dir, args.bag.name):
        print(path)
    return 0
