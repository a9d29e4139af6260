"""One sweep point where it is scheduled: its models, the coupled run, its result row.

Runs in a Dask worker process (or in the sweep process with --serial): no rclpy, no file
written. Each process builds its models once per configuration and reuses them: the
DrivelineSimulator of a (topology, parameters, lining, overrides) configuration is kept
(per thread, the last SIMULATORS_PER_THREAD) and DrivelineSimulator.restart(0) before the
next point, which gives the numbers of a fresh one bit for bit (tested); the thermal
network, which cannot be rewound, is built new from its cached parameter set (about
20 us); profiles are read once (axes.profile_of). The numba kernel compiles once per process and is
cached on disk (cache=True).

A point that fails (a value the model rejects, a divergence) returns its row with the
error text and no outputs; it never raises.
"""
import threading
import time
from collections import OrderedDict
from functools import lru_cache

import numpy as np

from clutch_bringup import coupled, coupled_metrics
from clutch_bringup.sweep import axes
from clutch_dynamics.simulator import DrivelineSimulator
from clutch_thermal.network import ThermalNetwork
from clutch_thermal.parameters import load_parameters

#: DrivelineSimulators kept per worker thread (least recently used dropped first)
SIMULATORS_PER_THREAD = 16
_local = threading.local()


def _frozen(mapping):
    return tuple(sorted(mapping.items()))


def simulator_for(arguments):
    """The worker thread's DrivelineSimulator for these coupled.simulate arguments, at t = 0."""
    key = (arguments['topology'], arguments['dynamics_parameters'], arguments['lining'],
           arguments['period_ns'], _frozen(arguments['dynamics_overrides']))
    cache = _local.__dict__.setdefault('simulators', OrderedDict())
    simulator = cache.pop(key, None)
    if simulator is None:
        simulator = DrivelineSimulator.from_config(
            topology=arguments['topology'], parameters=arguments['dynamics_parameters'],
            lining=arguments['lining'], period_s=arguments['period_ns'] / 1e9,
            **arguments['dynamics_overrides'])
    else:
        simulator.restart(0.0)
    cache[key] = simulator
    while len(cache) > SIMULATORS_PER_THREAD:
        cache.popitem(last=False)
    return simulator


@lru_cache(maxsize=64)
def _thermal_parameters(path, lining, overrides):
    return load_parameters(path, lining, **dict(overrides))


def run(config):
    """The coupled run (CoupledResult) of an axes.PointConfiguration."""
    arguments = config.simulate_arguments()
    simulator = simulator_for(arguments)
    network = None
    if arguments['thermal_coupling']:
        network = ThermalNetwork(_thermal_parameters(
            arguments['thermal_parameters'], config.thermal_lining, _frozen(arguments['thermal_overrides'])))
    axes.check_models(config, simulator.params, simulator.lining,
                      network.params if network is not None else None)
    loads = axes.clamp_loads(config)
    result = coupled.simulate(loads, **axes.driver_inputs(config),
                              period_ns=arguments['period_ns'],
                              thermal_coupling=arguments['thermal_coupling'],
                              coupling_periods=arguments['coupling_periods'],
                              lining_temperature_C=arguments['lining_temperature_C'],
                              simulator=simulator, network=network)
    finite = np.isfinite(result.dynamics).all(axis=1)
    if not finite.all():
        raise FloatingPointError(f'divergence: the driveline state is not finite from '
                                 f't = {result.t[np.argmin(finite)]:g} s')
    return result


def warm_up():
    """Import and load what a point runs (the compiled kernels from numba's disk cache,
    scipy.signal for the judder index) with a few periods of the paper's engagement and
    their report, so the first point does not wait for them."""
    coupled_metrics.report(coupled.simulate(np.full(40, 500.0), coupling_periods=10))


def run_point(task):
    """The row of one point: {'point', axis values..., outputs..., 'error', 'wall_time_s'}."""
    start = time.perf_counter()
    row = {'point': task.index, **task.values}
    try:
        report = coupled_metrics.report(run(axes.configure(task.base, {**task.fixed, **task.values})))
        row.update({name: report[name] for name in task.outputs}, error='')
    except Exception as error:      # noqa: BLE001 -- a failed point is a row, never the sweep's end
        row.update(dict.fromkeys(task.outputs), error=f'{type(error).__name__}: {error}')
    row['wall_time_s'] = time.perf_counter() - start
    return row
