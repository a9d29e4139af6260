"""Argument helpers and validators shared by the ``inspect`` verbs.

Validators raise ``argparse.ArgumentTypeError`` with the accepted range in the message.
"""
import argparse
from pathlib import Path

from clutch_bag.csv_export import FieldPathError, parse_field


def bag_path(text):
    """An existing bag: a rosbag2 directory or an ``.mcap`` file."""
    path = Path(text)
    if not path.exists():
        raise argparse.ArgumentTypeError(f'{text}: no such bag (expected a rosbag2 directory '
                                         'or an .mcap file)')
    return path


def new_path(text):
    """A path that does not exist yet (for outputs that are directories)."""
    path = Path(text)
    if path.exists():
        raise argparse.ArgumentTypeError(f'{text} already exists; choose a new path')
    return path


def field_list(text):
    """Comma-separated field paths, e.g. ``angular_velocity[2],vehicle_speed``."""
    try:
        return [parse_field(part.strip()) for part in text.split(',') if part.strip()]
    except FieldPathError as error:
        raise argparse.ArgumentTypeError(str(error)) from error


def add_bag_argument(parser, name='bag', help_text='rosbag2 directory or .mcap file'):
    parser.add_argument(name, type=bag_path, help=help_text)


def add_progress_argument(parser):
    parser.add_argument('--no-progress', dest='progress', action='store_false',
                        help='do not show reading progress on stderr')


def add_namespace_argument(parser):
    parser.add_argument('--namespace', metavar='NS',
                        help='the suite (rig) to read in a bag that holds several, e.g. /rig1 '
                        '(default: the bag\'s only one)')
