"""sweep: operating maps of the offline coupled model, run on Dask.

  sweep run SWEEP.yaml [-o DIR] [--resume] [--scheduler tcp://HOST:PORT | --workers N | --serial]
  sweep map DIR [--x AXIS --y AXIS] [--fix AXIS=VALUE] [--aggregate max] [--limit OUTPUT=MAX]
  sweep cluster start [--workers N] | stop

`run` checks the whole sweep file first (one line naming the file, the axis and the
problem, exit 2, before any point runs), then runs every point through
clutch_bringup.coupled.simulate on a local Dask cluster (default), an existing one
(--scheduler) or in this process (--serial), writes each finished point to DIR at once,
merges them into DIR/results.parquet (and results.csv with --csv), and draws the maps
of the file's `map:` block into DIR/maps. A killed or interrupted sweep continues with
the same command and --resume, running only the points it has no row of.
`map` draws the maps of a results directory over any two axes.
`cluster start` keeps a local cluster running in the background (its workers with the
compiled kernels loaded) that every `run` without --scheduler, --workers or --serial
uses, so a sweep starts in about a second; `cluster stop` ends it.
Exit codes: 0 done (failed points are rows with their error), 1 cluster unreachable,
2 bad input, 130 interrupted (the rows so far are kept and merged).
"""
import argparse
import signal
import sys
import textwrap
import time
from datetime import datetime
from pathlib import Path

import yaml

from clutch_bringup.coupled_metrics import OUTPUTS
from clutch_bringup.sweep import cluster, run
from clutch_bringup.sweep.file import AGGREGATES, MapSpec, SweepError, load_sweep, shipped_sweeps
from clutch_bringup.sweep.region import MapInputError
from clutch_bringup.sweep.store import StoreError, SweepStore, read_manifest

SWEEP_FILE_HELP = """sweep file (YAML):
  sweep:
    scenario: engagement_new        # base run: shipped scenario or .yaml path
    fixed: {duration_s: 0.8}        # set for every point
    axes:                           # name: [values] or {from: a, to: b, count: n}
      engagement_time_s: [0.3, 0.5, 0.7]
      lining_state: {from: 0.0, to: 1.0, count: 5}
    sampling: grid                  # grid | random | latin_hypercube (+ points: N, seed: S)
    outputs: [judder_index_rad_s2, peak_disc_temperature_C]
    map: {x: engagement_time_s, y: lining_state, aggregate: max,
          limits: {judder_index_rad_s2: 300, peak_disc_temperature_C: 21}}
axes: engagement_time_s, clamp_load_peak_N, lining_state, the scenario keys lining,
  profile, duration_s, publish_rate_hz, thermal_coupling, lining_temperature_C, and any
  driveline or thermal parameter by name (engine_mean_torque_Nm, vehicle_mass_kg,
  grade_rad, initial_temperature_C, ...).
outputs: """ + textwrap.fill(', '.join(OUTPUTS) + ' (and always error, wall_time_s).',
                               width=88, subsequent_indent='  ') + f"""
shipped sweeps: {', '.join(shipped_sweeps())}
examples: sweep run engagement_map
          sweep run my_sweep.yaml -o results/my_sweep --scheduler tcp://scheduler-host:8786
          sweep run my_sweep.yaml -o results/my_sweep --resume
          sweep map results/my_sweep --x lining_state --y engine_mean_torque_Nm --limit judder_index_rad_s2=300"""


def _name_value(text, parse):
    name, sep, value = text.partition('=')
    if not sep or not name:
        raise argparse.ArgumentTypeError(f'expected NAME=VALUE, got {text!r}')
    return name, parse(value)


def _fixed_value(text):
    return _name_value(text, yaml.safe_load)      # 0.5 -> float, true -> bool, new -> str


def _workers(text):
    try:
        count = int(text)
    except ValueError:
        count = 0
    if count < 1:
        raise argparse.ArgumentTypeError(f'must be a whole number >= 1, got {text!r}')
    return count


def _limit(text):
    def number(value):
        try:
            return float(value)
        except ValueError:
            raise argparse.ArgumentTypeError(f'the limit must be a number, got {value!r}') from None
    return _name_value(text, number)


def add_run_arguments(parser):
    parser.add_argument('sweep_file', metavar='SWEEP', help='the sweep file (.yaml), or a shipped one by name')
    parser.add_argument('-o', '--output', metavar='DIR',
                        help='results directory (default results/sweep-<name>-<date-time>)')
    parser.add_argument('--resume', action='store_true',
                        help='continue the sweep in --output: run only the points without a row')
    where = parser.add_mutually_exclusive_group()
    where.add_argument('--scheduler', metavar='tcp://HOST:PORT',
                       help='run on this existing Dask cluster (default: a local cluster)')
    where.add_argument('--workers', type=_workers, metavar='N',
                       help='local cluster: worker processes (default: the cores available)')
    where.add_argument('--serial', action='store_true', help='run in this process, no Dask')
    parser.add_argument('--csv', action='store_true', help='also write results.csv')
    parser.add_argument('--no-progress', dest='progress', action='store_false',
                        help='no progress bar')
    parser.add_argument('--no-maps', dest='maps', action='store_false',
                        help="do not draw the sweep file's map")


def add_map_arguments(parser):
    parser.add_argument('directory', metavar='DIR', help='results directory of `sweep run`')
    parser.add_argument('--x', help="axis across (default: the sweep file's map.x)")
    parser.add_argument('--y', help="axis up (default: the sweep file's map.y)")
    parser.add_argument('--fix', action='append', type=_fixed_value, default=[], metavar='AXIS=VALUE',
                        help='keep only the rows at this value of another axis (repeatable)')
    parser.add_argument('--aggregate', choices=AGGREGATES,
                        help='over the other axes (default: the map block or max)')
    parser.add_argument('--limit', action='append', type=_limit, default=[], metavar='OUTPUT=MAX',
                        help='operating region: OUTPUT <= MAX (repeatable), e.g. '
                             'judder_index_rad_s2=300 --limit peak_disc_temperature_C=25')
    parser.add_argument('-o', '--output', metavar='DIR', help='where the PNGs go (default DIR/maps)')


def _print_region(paths, lines):
    for line in lines:
        print(line)
    for path in paths:
        print(f'map: {path}')


def _where(args):
    if args.serial:
        return 'in this process'
    if args.scheduler:
        return f'on the Dask cluster at {args.scheduler}'
    state = cluster.running() if args.workers is None else None
    if state is not None:
        return f"on the sweep cluster of {state['workers']} workers at {state['address']}"
    return f'on a local Dask cluster of {args.workers or run.available_cores()} workers'


def run_main(*, args):
    sweep = load_sweep(args.sweep_file)
    stamp = datetime.now().strftime('%Y%m%d-%H%M%S')
    directory = Path(args.output or f'results/sweep-{sweep.name}-{stamp}')
    where = _where(args)
    print(f'sweep {sweep.name}: {sweep.points} points ({sweep.sampling}), {where} -> {directory}',
          file=sys.stderr)
    store = SweepStore(directory, sweep)
    start = time.monotonic()
    try:
        table, ran = run.run_sweep(sweep, store, resume=args.resume, scheduler=args.scheduler,
                                   workers=args.workers, serial=args.serial, csv=args.csv,
                                   progress=args.progress)
    except KeyboardInterrupt:                  # Ctrl-C, or SIGTERM (main)
        print(f'sweep: interrupted: {len(store.done())} of {sweep.points} points done, kept in {directory}; '
              f'continue with: sweep run {args.sweep_file} -o {directory} --resume', file=sys.stderr)
        return 130
    elapsed = time.monotonic() - start
    failed = sum(1 for error in table['error'].to_pylist() if error)
    rate = f', {ran / elapsed:.2f} points/s' if ran else ''
    print(f'sweep {sweep.name}: {table.num_rows} rows ({ran} run now in {elapsed:.1f} s{rate}; '
          f'{failed} failed: see the error column) -> {store.results}', file=sys.stderr)
    if args.maps and sweep.map is not None:
        from clutch_bringup.sweep.maps import maps_of_results     # matplotlib: only to draw
        _print_region(*maps_of_results(directory, sweep.map))
    return 0


def map_main(*, args):
    manifest = read_manifest(args.directory)
    base = MapSpec(**manifest['map']) if manifest.get('map') else MapSpec(None, None)
    spec = MapSpec(args.x or base.x, args.y or base.y, args.aggregate or base.aggregate,
                   dict(args.fix) if args.fix else base.fixed, dict(args.limit) if args.limit else base.limits)
    problem = spec.problem(manifest['axes'], manifest['outputs'])
    if problem:
        raise SweepError(args.directory, problem[0], problem[1])
    from clutch_bringup.sweep.maps import maps_of_results
    _print_region(*maps_of_results(args.directory, spec, args.output))
    return 0


def cluster_main(*, args):
    if args.action == 'start':
        state = cluster.start(args.workers or run.available_cores())
        print(f"sweep cluster: {state['workers']} workers at {state['address']} (pid {state['pid']}); "
              '`sweep run` uses it until `sweep cluster stop`')
        return 0
    state = cluster.stop()
    print('sweep cluster: stopped' if state else 'sweep cluster: none was running')
    return 0


def add_cluster_arguments(parser):
    parser.add_argument('action', choices=('start', 'stop'))
    parser.add_argument('--workers', type=_workers, metavar='N',
                        help='start: worker processes (default: the cores available)')


def build_parser():
    parser = argparse.ArgumentParser(prog='sweep', description=__doc__, epilog=SWEEP_FILE_HELP,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    verbs = parser.add_subparsers(dest='verb', required=True, metavar='{run,map,cluster}')
    run_verb = verbs.add_parser('run', help='run a sweep file', description=__doc__, epilog=SWEEP_FILE_HELP,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    add_run_arguments(run_verb)
    run_verb.set_defaults(main=run_main)
    draw = verbs.add_parser('map', help='draw the maps of a results directory',
                            description='Heat maps of every output of a sweep over two axes, the '
                                        'other axes fixed (--fix) or aggregated (--aggregate), '
                                        'and the operating region inside the limits (--limit).')
    add_map_arguments(draw)
    draw.set_defaults(main=map_main)
    cluster_verb = verbs.add_parser('cluster', help='start or stop the long-lived local cluster',
                                    description=cluster.__doc__,
                                    formatter_class=argparse.RawDescriptionHelpFormatter)
    add_cluster_arguments(cluster_verb)
    cluster_verb.set_defaults(main=cluster_main)
    return parser


def main(argv=None):
    args = build_parser().parse_args(argv)
    signal.signal(signal.SIGTERM, signal.default_int_handler)    # SIGTERM as Ctrl-C: keep the rows
    try:
        return args.main(args=args)
    except (SweepError, StoreError, MapInputError) as error:
        print(f'sweep: error: {error}', file=sys.stderr)
        return 2
    except (run.ClusterError, cluster.ClusterStateError) as error:
        print(f'sweep: error: {error}', file=sys.stderr)
        return 1


if __name__ == '__main__':
    sys.exit(main())
