"""inspect recover BAG: rewrite what a hard-killed recorder left as a finalized bag."""
import sys

from clutch_bag import cli_args, recovery

HELP = 'rebuild a finalized bag + metadata.yaml from a bag cut short (kill -9)'


def add_arguments(parser):
    cli_args.add_bag_argument(parser)
    parser.add_argument('-o', '--output', type=cli_args.new_path, default=None,
                        help='new bag directory (default: BAG_recovered)')
    cli_args.add_progress_argument(parser)


def main(*, args):
    result = recovery.recover(args.bag, args.output, progress=args.progress)
    files = f' in {result.files} files' if result.files > 1 else ''
    print(f'recovered {result.messages} messages on {result.topics} topics{files} into '
          f'{result.output}')
    if result.skipped:
        print(f'note: {result.skipped}', file=sys.stderr)
    return 0
