"""A recorded bag's clamp_load commands, and the clamp load they hold at each period start
(the dynamics node's zero-order hold): the input of a re-simulation, offline or through
the nodes."""
import math

import numpy as np

from clutch_bag.bag_reader import BagError, BagReader, DecodeError, MessageDecoder

NS_PER_S = 1_000_000_000


class ResimulationError(RuntimeError):
    """A bag that cannot be re-simulated (message for the user)."""


def _stamp_ns(msg):
    return int(msg.header.stamp.sec) * NS_PER_S + int(msg.header.stamp.nanosec)


def read_commands(bag):
    """[(stamp_ns, clamp_load_N, source_id, raw message)] of the bag's /clamp_load, in order."""
    decoder = MessageDecoder()
    commands = []
    last_state_ns = None
    try:
        reader = BagReader(bag, progress=False)
        for raw in reader.messages({'/clamp_load', '/driveline_state'}):
            msg = decoder.decode(raw)
            if raw.channel.topic == '/driveline_state':
                last_state_ns = _stamp_ns(msg)
            else:
                commands.append((_stamp_ns(msg), float(msg.clamp_load), msg.source_id, raw))
    except (BagError, DecodeError) as error:
        raise ResimulationError(f'{bag}: {error}') from None
    if not commands:
        raise ResimulationError(f'{bag}: no /clamp_load messages to re-simulate')
    return commands, last_state_ns


def held_loads(commands, stamps_ns, source_id):
    """Clamp load [N] held at each stamp: the newest accepted command stamped <= it (ZOH)."""
    accepted = [(t, f) for t, f, source, _ in commands
                if (not source_id or source == source_id) and math.isfinite(f) and f >= 0.0]
    if not accepted:
        raise ResimulationError(f'no /clamp_load message from source {source_id!r} '
                                '(set --source-id, or "" for any source)')
    accepted.sort(key=lambda c: c[0])          # stable: equal stamps keep arrival order
    times = np.array([t for t, _ in accepted], dtype=np.int64)
    loads = np.array([f for _, f in accepted])
    index = np.searchsorted(times, np.asarray(stamps_ns, dtype=np.int64), side='right') - 1
    return np.where(index >= 0, loads[np.maximum(index, 0)], 0.0)
