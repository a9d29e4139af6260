"""What a recorded dynamics node took from its clamp_load: the one replay rule of a bag.

Every tool that drives the models again from a bag (resimulate offline and through the
nodes, the profile player's bag replay) takes its commands from here, and they are decided
by the dynamics node's own input guard (clutch_dynamics.input_guard.ClampLoadGuard), fed the
bag's clamp_load commands in the order they were recorded:
- the source: the commands of one source_id, by default the one the recorded dynamics node
  accepted (its `accepted source` on /diagnostics; '(any)' there = every source), else the
  bag's most frequent one; the others are `wrong_source`;
- stale and duplicate stamps: a command older than the newest one taken is `stale`; of two
  commands with the same stamp the later replaces the earlier, as in the live node;
- values: a NaN or infinite clamp load, engine torque demand or brake torque, a negative
  load or brake torque reject the whole command; loads and brake torques above a maximum
  are kept as recorded (the configuration that drives the models clamps them, as the live
  node does);
- with each command its driver inputs: the engine torque demand (None: not commanded) and
  the brake torque.
The guard's time windows (stale_timeout_s, future_tolerance_s) are judged on the node's
clock at arrival, which a bag does not hold: they are not replayed.

The recorded run's t = 0 (`origin_ns`) is the stamp of its first driveline_state (the
initial state) in the clamp_load topic's namespace, or the first command taken without one;
`end_ns` the stamp of its last driveline_state. Times of a replay count from the origin, so
a lockstep bag (simulated time from 0) and a realtime bag (system-clock stamps) replay alike.
"""
import math
import sys
from collections import Counter
from typing import NamedTuple

from clutch_bag.bag_reader import BagError, BagReader, DecodeError, MessageDecoder
from clutch_common import cdr
from clutch_dynamics.input_guard import ClampLoadGuard, GuardSettings

#: the dynamics node's /diagnostics: its status's hardware id and the key of its accepted source
DYNAMICS_HARDWARE_ID = 'clutch_dynamics'
ACCEPTED_SOURCE_KEY = 'accepted source'
ANY_SOURCE = '(any)'


class ReplayError(ValueError):
    """A bag whose commands cannot be replayed (one line for the user)."""


class TakenCommand(NamedTuple):
    """A command the recorded dynamics node took: in force from its stamp on."""

    stamp_ns: int                      # [ns, the bag's time axis]
    clamp_load_N: float
    engine_torque_demand_Nm: object    # None: not commanded
    brake_torque_Nm: float


class RecordedCommands(NamedTuple):
    topic: str                     # the bag's clamp_load topic
    source_id: str                 # the source replayed ('' = any, as the recorded node took)
    origin_ns: int                 # the recorded run's t = 0 on the bag's time axis
    end_ns: object                 # stamp of its last driveline_state (None without one)
    taken: list                    # [TakenCommand] in stamp order
    reactions: dict                # Reaction name -> count, over every command of the topic
    messages: list                 # the topic's readable RawMessages, in recorded order
    commands: list                 # their cdr.ClampLoadCommands

    def relative(self):
        """The taken commands with stamps from the recorded run's t = 0 [ns]."""
        return [c._replace(stamp_ns=c.stamp_ns - self.origin_ns) for c in self.taken]


def take(commands, source_id):
    """([TakenCommand], reaction counts) of cdr.ClampLoadCommands in arrival order, as the
    dynamics node's guard takes them from source_id ('' = any) (module doc)."""
    no_limit = sys.float_info.max       # the guard's settings are finite: never reached
    guard = ClampLoadGuard(GuardSettings(max_clamp_load_N=no_limit, accepted_source_id=source_id,
                                         stale_timeout_s=no_limit, future_tolerance_s=no_limit,
                                         input_timeout_s=math.inf))
    for c in commands:
        guard.offer(c.stamp_ns, c.stamp_ns, c.clamp_load, c.source_id, c.engine_torque_demand,
                    c.brake_torque)
    taken = [TakenCommand(stamp, load, *driver) for stamp, load, driver in guard.pending_commands()]
    return taken, dict(guard.counts)


class _Namespace:
    """What one namespace of the bag holds for a replay (read in one pass)."""

    def __init__(self):
        self.messages, self.commands, self.first_state_ns, self.last_state_ns = [], [], None, None
        self.accepted_source = None      # from the dynamics node's first /diagnostics


def _accepted_source(decoder, message, namespace):
    """The accepted source a dynamics node of namespace reports in a /diagnostics message
    (None if it reports none)."""
    try:
        array = decoder.decode(message)
    except DecodeError:
        return None
    for status in array.status:
        node = status.name.split(':', 1)[0]
        if status.hardware_id == DYNAMICS_HARDWARE_ID and node.rsplit('/', 1)[0] == namespace:
            for pair in status.values:
                if pair.key == ACCEPTED_SOURCE_KEY:
                    return '' if pair.value == ANY_SOURCE else pair.value
    return None


def _read(bag):
    """{namespace: _Namespace} of a bag's clamp_load / driveline_state / /diagnostics."""
    found, diagnostics, decoder = {}, [], MessageDecoder()
    try:
        for m in BagReader(bag, progress=False).messages():
            topic = m.channel.topic
            namespace, _, name = topic.rpartition('/')
            try:
                if name == 'clamp_load':
                    command = cdr.read_clamp_load(m.data)
                    space = found.setdefault(namespace, _Namespace())
                    space.messages.append(m)
                    space.commands.append(command)
                elif name == 'driveline_state':
                    space = found.setdefault(namespace, _Namespace())
                    space.last_state_ns = cdr.CdrReader(m.data).header_stamp_ns()
                    if space.first_state_ns is None:
                        space.first_state_ns = space.last_state_ns
                elif topic == '/diagnostics' and len(diagnostics) < 60:
                    diagnostics.append(m)      # the first minute is enough to find the node
            except cdr.CdrError:
                continue                        # the live node counts these as malformed, too
    except BagError as error:
        raise ReplayError(str(error)) from None
    for namespace, space in found.items():
        for m in diagnostics:
            space.accepted_source = _accepted_source(decoder, m, namespace)
            if space.accepted_source is not None:
                break
    return found


def read_recorded_commands(bag, source_id=''):
    """RecordedCommands of a bag (module doc) for the commands of source_id, '' = the source
    the recorded dynamics node accepted. ReplayError when the bag cannot be read, holds no
    single clamp_load topic, or no command of the source is taken."""
    spaces = {ns: space for ns, space in _read(bag).items() if space.messages}
    if len(spaces) != 1:
        raise ReplayError(f'{bag}: the bag must hold one clamp_load topic to replay, found '
                          f"{', '.join(ns + '/clamp_load' for ns in sorted(spaces)) or 'none'}")
    (namespace, space), = spaces.items()
    topic = f'{namespace}/clamp_load'
    if not space.commands:
        raise ReplayError(f'{bag}: no readable message on {topic}')
    if not source_id:
        source_id = space.accepted_source
    if source_id is None:
        source_id = Counter(c.source_id for c in space.commands).most_common(1)[0][0]
    taken, reactions = take(space.commands, source_id)
    if not taken:
        raise ReplayError(f'{bag}: no {topic} command of source {source_id!r} is usable '
                          f"({', '.join(f'{k} {v}' for k, v in reactions.items() if v)}); "
                          'name the source to replay')
    origin = space.first_state_ns if space.first_state_ns is not None else taken[0].stamp_ns
    return RecordedCommands(topic, source_id, origin, space.last_state_ns, taken, reactions,
                            space.messages, space.commands)
