"""A recorded bag as a profile: the clamp_load commands of a run played again (HIL-style
replay of a log into the live suite, or into the offline simulation).

The profile is the zero-order hold of the commands the recorded dynamics node took: which
ones is the one replay rule of clutch_bag.recorded_commands (the node's own input guard over
the recorded commands of the source it accepted), with their engine torque demand (NaN: not
commanded) and brake torque. Profile time 0 is the recorded run's t = 0; commands stamped
before it make the value at 0. Played with 'previous' interpolation on the same period grid,
a lockstep replay therefore gives the dynamics node the very inputs of the recorded run.
"""
import math
from pathlib import Path

import numpy as np

from clutch_driver_input.validation import (BRAKE_TORQUE, CLAMP_LOAD, ENGINE_TORQUE_DEMAND,
                                            ProfileError, Samples, check_samples)


def is_bag(path):
    """True for a rosbag2 directory (metadata.yaml or .mcap files inside) or an .mcap file."""
    path = Path(path)
    if path.is_dir():
        return (path / 'metadata.yaml').is_file() or any(path.glob('*.mcap'))
    return path.suffix == '.mcap'


def read_bag_samples(path, source_id=''):
    """Samples of a bag's taken commands of source_id ('' = the source the recorded dynamics
    node accepted; module doc)."""
    # clutch_bag (the bag reader, rosbags) is loaded only for a bag profile
    from clutch_bag.recorded_commands import ReplayError, read_recorded_commands
    try:
        recorded = read_recorded_commands(path, source_id)
    except ReplayError as error:
        raise ProfileError(path, None, f'{error}; if the bag was not finalized, recover it '
                           'first: inspect recover BAG') from None
    return recorded_samples(path, recorded)


def recorded_samples(path, recorded):
    """Samples of clutch_bag.recorded_commands.RecordedCommands: clamp load, engine torque
    demand (NaN where not commanded) and brake torque, times from the recorded run's t = 0."""
    taken = recorded.relative()
    before = [c for c in taken if c.stamp_ns <= 0]
    rows = [(0.0, *before[-1][1:])] if before else []
    rows += [(c.stamp_ns / 1e9, *c[1:]) for c in taken if c.stamp_ns > 0]
    if not rows:
        raise ProfileError(path, None, 'the bag has no command at or after its t = 0')
    times = np.array([row[0] for row in rows])
    loads = np.array([row[1] for row in rows])
    demands = np.array([math.nan if row[2] is None else row[2] for row in rows])
    brakes = np.array([row[3] for row in rows])
    lines = np.zeros(len(rows), dtype=np.int64)          # a bag has no lines: 0
    return check_samples(Samples(path=str(path), signal=CLAMP_LOAD, times_s=times, values=loads,
                                 lines=lines, channels={ENGINE_TORQUE_DEMAND: demands,
                                                        BRAKE_TORQUE: brakes}))
