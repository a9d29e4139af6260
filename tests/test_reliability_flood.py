"""A clamp_load flood (10 kHz from an outside publisher, 3 s) on dynamics_node running
realtime at 1 kHz: the node survives, keeps publishing during the flood, its RSS stays
bounded, and every message delivered to it is counted on /diagnostics. Rate figures under flood are for
benchmarks/bench_flood.py (no timing assertions here)."""
import time
from pathlib import Path

import pytest
from clutch_msgs.msg import ClampLoad

from clutch_common.stamps import split_ns

from test_dynamics_node import DynamicsBench, start_node

pytestmark = pytest.mark.ros

FLOOD_RATE_HZ = 10000
FLOOD_S = 3.0
RSS_GROWTH_LIMIT_KIB = 20 * 1024     # the reader history (depth 1000) bounds the queue


def rss_kib(pid):
    for line in Path(f'/proc/{pid}/status').read_text().splitlines():
        if line.startswith('VmRSS:'):
            return int(line.split()[1])
    raise AssertionError(f'no VmRSS for {pid}')


@pytest.fixture
def stepping(processes):
    """(node, bench): a realtime dynamics_node past its first 100 periods, a bench connected."""
    node = start_node(processes, 'controller_wait_s:=0.0')
    bench = DynamicsBench()
    try:
        bench.connect(node, processes)
        assert bench.spin_until(lambda: len(bench.states) > 100, 20.0), processes.output(node)
        yield node, bench
    finally:
        bench.close()


def publish_paced(bench, clamp_load_N, rate_hz, seconds):
    """clamp_load from the accepted source, stamped with the system clock (the realtime time
    base), at rate_hz for seconds (in batches of rate_hz / 1 kHz); returns how many were sent."""
    sent, start = 0, time.monotonic()
    while time.monotonic() - start < seconds:
        for _ in range(max(1, rate_hz // 1000)):
            msg = ClampLoad(clamp_load=clamp_load_N, pedal_position=0.5, source_id='profile_player')
            msg.header.stamp.sec, msg.header.stamp.nanosec = split_ns(time.time_ns())
            bench.clamp_publisher.publish(msg)
            sent += 1
        bench.executor.spin_once(timeout_sec=0.0)
        time.sleep(max(0.0, start + sent / rate_hz - time.monotonic()))
    return sent


def test_flood_of_clamp_load_is_survived_counted_and_memory_stays_bounded(processes, stepping):
    node, bench = stepping
    rss_start = rss_kib(node.pid)
    contacts_before = len(bench.contacts)
    sent = publish_paced(bench, 3000.0, FLOOD_RATE_HZ, FLOOD_S)
    assert node.poll() is None, processes.output(node)
    assert len(bench.contacts) > contacts_before + 100        # kept publishing
    assert rss_kib(node.pid) - rss_start < RSS_GROWTH_LIMIT_KIB
    # once the flood is over the node catches up; every message delivered got one reaction
    # (samples dropped from the depth-1000 reader history while the node lagged are not
    # delivered, hence received <= sent)
    def settled():
        if not bench.diagnostics:
            return False
        values = bench.last_diagnostic()[1]
        return int(values['lag now [periods]']) == 0 and int(values['clamp_load received']) > 0
    assert bench.spin_until(settled, 30.0)
    bench.spin_until(lambda: False, 1.2)
    values = bench.last_diagnostic()[1]
    received = int(values['clamp_load received'])
    reacted = sum(int(values[f'clamp_load {name}']) for name in (
        'accepted', 'clamped', 'wrong_source', 'stale', 'future', 'non_finite', 'negative'))
    assert reacted == received <= sent
    assert processes.interrupt(node) == 0


def test_a_stream_of_rejected_clamp_load_logs_one_warning_a_second_with_the_count(processes, stepping):
    node, bench = stepping
    publish_paced(bench, float('nan'), 2000, 2.5)
    bench.spin_until(lambda: False, 1.2)
    assert processes.interrupt(node) == 0
    warnings = [line for line in processes.output(node).splitlines()
                if '[WARN]' in line and 'clamp_load' in line]
    assert 2 <= len(warnings) <= 4, warnings        # one per second of the stream
    assert any('more since the last warning' in line for line in warnings), warnings
