"""inspect info BAG: topics, types, counts, rates, duration and size, like ``ros2 bag info``."""
import sys

from clutch_bag import cli_args
from clutch_bag.bag_info import format_summary, summarize

HELP = 'topics, types, message counts, rates, duration and size of a bag'


def add_arguments(parser):
    cli_args.add_bag_argument(parser)
    cli_args.add_progress_argument(parser)


def main(*, args):
    summary = summarize(args.bag, progress=args.progress)
    print(format_summary(summary))
    if summary.skipped:
        print(f'warning: {summary.skipped}', file=sys.stderr)
    return 0
