"""inspect: look into clutch-hil bags without a ROS graph (no rclpy needed).

    inspect info BAG                 topics, types, counts, rates, duration, size
    inspect report BAG               engagement metrics (see ``inspect report --help``)
    inspect plot BAG -o DIR          PNG figures like the paper's Figs. 5-8
    inspect csv BAG --topic T --fields F1,F2   chosen fields to CSV
    inspect compare A B [-o DIR]     two bags side by side
    inspect recover BAG              finalize a bag cut short by kill -9

Errors are one line on stderr with exit code 2 (never a traceback); a damaged bag is
read as far as possible and a warning says what was skipped.
"""
import argparse
import sys

from clutch_bag.bag_reader import BagError
from clutch_bag.bag_writer import BagWriteError
from clutch_bag.csv_export import FieldPathError
from clutch_bag.engagement import AmbiguousBag
from clutch_bag.verb import compare, csv, info, plot, recover, report

VERBS = {'info': info, 'report': report, 'plot': plot, 'csv': csv, 'compare': compare,
         'recover': recover}


def build_parser():
    parser = argparse.ArgumentParser(
        prog='inspect', description=__doc__.split('\n\n')[0],
        epilog='\n\n'.join(__doc__.split('\n\n')[1:]),
        formatter_class=argparse.RawDescriptionHelpFormatter)
    verbs = parser.add_subparsers(dest='verb', metavar='VERB', required=True)
    for name, module in VERBS.items():
        sub = verbs.add_parser(name, help=module.HELP,
                               description=getattr(module, 'DESCRIPTION', module.__doc__),
                               formatter_class=argparse.RawDescriptionHelpFormatter)
        module.add_arguments(sub)
        sub.set_defaults(verb_main=module.main)
    return parser


def main(argv=None):
    args = build_parser().parse_args(argv)
    try:
        return args.verb_main(args=args)
    except (BagError, BagWriteError, FieldPathError, AmbiguousBag) as error:
        print(f'inspect {args.verb}: error: {error}', file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f'inspect {args.verb}: interrupted', file=sys.stderr)
        return 130
    except BrokenPipeError:
        return 0


if __name__ == '__main__':
    sys.exit(main())
