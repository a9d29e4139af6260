"""Hostile clamp_load over DDS (hypothesis): messages with NaN, +-inf, negative, huge loads,
stamps from the future, the past or zero, random source ids, every field random, published
to a running dynamics_node in lockstep. Every time the clamp load the node puts in use
equals what ClampLoadGuard (external input is untrusted) decides for the same
sequence, computed here, and no output is ever non-finite.

Each example: one hostile message H, then one good command G (source profile_player,
stamped at the node's current t_k) so that lockstep always advances. The node advances as
soon as it holds input for t_k (possibly after H alone, possibly several periods when H is
accepted with a stamp ahead); the mirror guard below replays exactly that.
"""
import math

import pytest
import numpy as np
from clutch_msgs.msg import ClampLoad
from hypothesis import HealthCheck, given, settings, strategies as st

from clutch_common.stamps import join_ns
from clutch_dynamics.input_guard import ClampLoadGuard, GuardSettings
from clutch_dynamics.parameters import load_parameters

from ros_bench import set_stamp
from test_dynamics_node import DynamicsBench, PERIOD_NS, assert_finite, start_node

pytestmark = pytest.mark.ros

FUTURE_TOLERANCE_S = 0.02      # 20 periods: accepted stamps ahead stay within a short wait
STALE_TIMEOUT_S = 0.005
GOOD_LOAD_N = 1000.0
MAX_STAMP_NS = 2 ** 31 * 10 ** 9

loads = st.one_of(st.sampled_from([math.nan, math.inf, -math.inf, -0.0, 0.0, -1.0, 1e300, 5e4, 12000.0]),
                  st.floats(allow_nan=True, allow_infinity=True))
sources = st.one_of(st.sampled_from(['profile_player', '', 'Profile_Player', 'profile_player ']),
                    st.text(st.characters(blacklist_categories=('Cs',), blacklist_characters='\x00'),
                            max_size=24))
stamp_offsets_ns = st.one_of(                          # relative to the node's t_k
    st.sampled_from([0, -PERIOD_NS, PERIOD_NS, -10 ** 9, 10 ** 9, 3 * 10 ** 9]),
    st.integers(-10 * PERIOD_NS, 25 * PERIOD_NS))
absolute_stamps = st.one_of(st.just((0, 0)),           # zero stamp
                            st.tuples(st.integers(-2 ** 31, 2 ** 31 - 1), st.integers(0, 2 ** 32 - 1)))


def hostile_messages():
    """(stamp: ('offset', ns) or ('absolute', (sec, nanosec)), load, pedal, source)."""
    stamps = st.one_of(stamp_offsets_ns.map(lambda ns: ('offset', ns)),
                       absolute_stamps.map(lambda t: ('absolute', t)))
    return st.tuples(stamps, loads, st.floats(allow_nan=True, allow_infinity=True), sources)


class MirroredNode:
    """The test's prediction: the node's guard and its lockstep advance, replayed."""

    def __init__(self, guard_settings):
        self.guard = ClampLoadGuard(guard_settings)
        self.now_ns = 0
        self.expected = []      # clamp load in use over period k, k = 0, 1, ...

    def offer(self, stamp_ns, load_N, source):
        reaction = self.guard.offer(self.now_ns, stamp_ns, load_N, source)
        while self.guard.holds_input_for(self.now_ns):
            self.expected.append(self.guard.held_at(self.now_ns))
            self.now_ns += PERIOD_NS
        return reaction


def test_hostile_clamp_load_gets_the_guard_reaction_and_no_nan_ever(processes):
    max_clamp_load_N = load_parameters(None).max_clamp_load_N
    node = start_node(processes, 'time_mode:=lockstep', 'thermal_coupling:=false',
                      f'future_tolerance_s:={FUTURE_TOLERANCE_S}', f'stale_timeout_s:={STALE_TIMEOUT_S}')
    bench = DynamicsBench()
    try:
        bench.connect(node, processes)
        assert bench.spin_until(lambda: bench.clocks, 20.0), processes.output(node)
        mirror = MirroredNode(GuardSettings(
            max_clamp_load_N=max_clamp_load_N, accepted_source_id='profile_player',
            stale_timeout_s=STALE_TIMEOUT_S, future_tolerance_s=FUTURE_TOLERANCE_S,
            input_timeout_s=math.inf))
        reactions = set()

        def publish(stamp_ns_or_pair, load_N, pedal, source):
            msg = ClampLoad(clamp_load=load_N, pedal_position=pedal, source_id=source)
            if isinstance(stamp_ns_or_pair, tuple):
                msg.header.stamp.sec, msg.header.stamp.nanosec = stamp_ns_or_pair
                stamp_ns = join_ns(*stamp_ns_or_pair)
            else:
                stamp_ns = stamp_ns_or_pair
                set_stamp(msg.header.stamp, stamp_ns)
            bench.clamp_publisher.publish(msg)
            return mirror.offer(stamp_ns, load_N, source)

        @settings(max_examples=200, deadline=None, derandomize=True, database=None,
                  suppress_health_check=[HealthCheck.too_slow])
        @given(hostile_messages())
        def example(hostile):
            (kind, stamp), load_N, pedal, source = hostile
            if kind == 'offset':
                stamp = max(0, mirror.now_ns + stamp)
                if stamp >= MAX_STAMP_NS:
                    return
            reactions.add(publish(stamp, load_N, pedal, source))
            publish(mirror.now_ns, GOOD_LOAD_N, 0.5, 'profile_player')
            periods = len(mirror.expected)
            assert bench.spin_until(lambda: len(bench.contacts) >= periods + 1, 20.0), \
                processes.output(node)
            # the contact stamped t_k+1 carries the clamp load in use over period k
            in_use = [c.clamp_load for c in bench.contacts[1:periods + 1]]
            assert in_use == mirror.expected
            assert np.isfinite(in_use).all()

        example()
        bench.spin_until(lambda: False, 0.2)
        assert len(bench.contacts) == len(mirror.expected) + 1    # nothing unexpected after
        assert_finite(bench)
        assert {'accepted', 'clamped', 'wrong_source', 'stale', 'future', 'non_finite',
                'negative'} <= reactions
    finally:
        bench.close()
