"""A recorded bag as a profile: the clamp_load commands of a run played again (HIL-style
replay of a log into the live suite, or into the offline simulation).

The profile is the zero-order hold of the commands the dynamics node took (what it used
for each period): the commands of the bag's one command source (the most frequent
source_id of its clamp_load topic), with a finite clamp load >= 0 and finite driver
inputs, in stamp order, each newer than the one before (an older stamp would have been
rejected as stale; at one stamp the later command replaces the earlier, as in the guard).
Profile time 0 is the recorded run's t = 0: the stamp of its first driveline_state (the
initial state), or of its first command without one; commands stamped before it make the
value at 0. Played with 'previous' interpolation on the same period grid, a lockstep
replay therefore gives the dynamics node the very inputs of the recorded run.
"""
import math
from collections import Counter
from pathlib import Path

import numpy as np
from mcap.exceptions import McapError
from mcap.reader import make_reader

from clutch_common import cdr
from clutch_driver_input.validation import (BRAKE_TORQUE, CLAMP_LOAD, ENGINE_TORQUE_DEMAND,
                                            ProfileError, Samples, check_samples)


def is_bag(path):
    """True for a rosbag2 directory (metadata.yaml or .mcap files inside) or an .mcap file."""
    path = Path(path)
    if path.is_dir():
        return (path / 'metadata.yaml').is_file() or any(path.glob('*.mcap'))
    return path.suffix == '.mcap'


def mcap_files(path):
    path = Path(path)
    return sorted(path.glob('*.mcap')) if path.is_dir() else [path]


def read_messages(path):
    """[(topic, CDR bytes)] of the bag's clamp_load and driveline_state topics, in log order."""
    messages = []
    for file in mcap_files(path):
        try:
            with open(file, 'rb') as stream:
                for _, channel, message in make_reader(stream).iter_messages():
                    if channel.topic.endswith(('/clamp_load', '/driveline_state')):
                        messages.append((channel.topic, message.data))
        except (McapError, OSError, ValueError, EOFError, KeyError) as error:
            raise ProfileError(path, None, f'cannot read the bag ({type(error).__name__}: {error}); '
                               'if it was not finalized, recover it first: inspect recover BAG') from None
    return messages


def held_commands(path, messages):
    """(origin [ns], [(stamp [ns], load [N], demand [N m] or NaN, brake [N m])]) the dynamics
    node took, in stamp order (module doc)."""
    topics = sorted({topic for topic, _ in messages if topic.endswith('/clamp_load')})
    if len(topics) != 1:
        raise ProfileError(path, None, 'the bag must hold one clamp_load topic to replay, found '
                           f'{topics or "none"}')
    commands, origin = [], None
    for topic, data in messages:
        try:
            if topic.endswith('/driveline_state'):
                if origin is None and topic.rsplit('/', 1)[0] == topics[0].rsplit('/', 1)[0]:
                    origin = cdr.CdrReader(data).header_stamp_ns()
            else:
                commands.append(cdr.read_clamp_load(data))
        except cdr.CdrError:
            continue
    if not commands:
        raise ProfileError(path, None, f'no readable message on {topics[0]}')
    source = Counter(c.source_id for c in commands).most_common(1)[0][0]
    taken = []
    for c in commands:
        demand = math.nan if c.engine_torque_demand is None else c.engine_torque_demand
        values = (c.clamp_load, c.brake_torque, 0.0 if math.isnan(demand) else demand)
        if c.source_id != source or not all(map(math.isfinite, values)) or c.clamp_load < 0 \
                or c.brake_torque < 0:
            continue
        if taken and c.stamp_ns < taken[-1][0]:
            continue                                     # stale: older than the last taken
        if taken and c.stamp_ns == taken[-1][0]:
            taken.pop()                                  # the later one replaces it
        taken.append((c.stamp_ns, c.clamp_load, demand, c.brake_torque))
    return (origin if origin is not None else taken[0][0]), taken


def read_bag_samples(path):
    """Samples of a bag's commands (module doc): clamp load, engine torque demand (NaN where
    not commanded) and brake torque, times from the recorded run's t = 0."""
    origin, taken = held_commands(path, read_messages(path))
    before = [c for c in taken if c[0] <= origin]
    after = [c for c in taken if c[0] > origin]
    rows = ([(0.0,) + before[-1][1:]] if before else []) + [((c[0] - origin) / 1e9,) + c[1:]
                                                             for c in after]
    if not rows:
        raise ProfileError(path, None, 'the bag has no command at or after its t = 0')
    array = np.array(rows, dtype=float)
    lines = np.zeros(len(rows), dtype=np.int64)          # a bag has no lines: 0
    return check_samples(Samples(path=str(path), signal=CLAMP_LOAD, times_s=array[:, 0],
                                 values=array[:, 1], lines=lines,
                                 channels={ENGINE_TORQUE_DEMAND: array[:, 2],
                                           BRAKE_TORQUE: array[:, 3]}))
