"""`ros2 run clutch_dynamics modes`: natural frequencies and mode shapes of a driveline."""
import argparse
import sys

import numpy as np

from .parameters import DEFAULT_TOPOLOGY, data_path
from .topology import TopologyError, load_topology
from .modes import RIGID_TOL_HZ, locked_modes, proportional_beta, slipping_modes


def build_parser():
    parser = argparse.ArgumentParser(
        prog='modes',
        description='Natural frequencies (Eq. 24) and mode shapes (Eq. 25) of the slipping '
                    'and the locked driveline, from the energy-derived matrices.')
    parser.add_argument('--topology', default=str(data_path(DEFAULT_TOPOLOGY)),
                        help='topology YAML (default: the paper\'s powertrain, %(default)s)')
    parser.add_argument('--shapes', action='store_true',
                        help='also print the mode shapes (mass-normalised, per coordinate)')
    parser.add_argument('--damping-ratio', type=float, default=0.03,
                        help='zeta for the proportional damping beta = 2 zeta / omega_n '
                             '(Eq. 23), printed per mode (default %(default)s)')
    return parser


def print_modes(title, modes, shapes, topology, zeta):
    print(f'{title} ({len(modes.names)} coordinates)')
    print(f'  {"mode":>4}  {"f [Hz]":>10}  {"beta [s] (zeta=%g)" % zeta:>20}')
    for j, f in enumerate(modes.frequencies_hz):
        beta = f'{2 * zeta / (2 * np.pi * f):.3e}' if f > RIGID_TOL_HZ else 'rigid'
        print(f'  {j + 1:>4}  {f:>10.2f}  {beta:>20}')
    if shapes:
        width = max(len(n) for n in modes.names)
        print('  shapes (columns = modes):')
        for i, name in enumerate(modes.names):
            row = ' '.join(f'{modes.shapes[i, j]:+8.3f}' for j in range(len(modes.names)))
            print(f'  {name:>{width}} {row}')


def main(argv=None):
    args = build_parser().parse_args(argv)
    try:
        topology = load_topology(args.topology)
    except TopologyError as exc:
        print(f'modes: {exc}', file=sys.stderr)
        return 2
    print_modes('slipping clutch', slipping_modes(topology), args.shapes, topology, args.damping_ratio)
    print_modes('locked clutch', locked_modes(topology), args.shapes, topology, args.damping_ratio)
    if topology.shafts:
        print(f'proportional damping of the first elastic mode: beta = '
              f'{proportional_beta(topology, args.damping_ratio, 1):.4e} s')
    return 0


def run():
    """Entry point: main() with a quiet exit when the output pipe closes (| head)."""
    try:
        return main()
    except BrokenPipeError:
        sys.stderr.close()
        return 0


if __name__ == '__main__':
    sys.exit(run())
