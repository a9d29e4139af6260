"""The Foxglove WebSocket bridge (clutch_bag foxglove_bridge), tested with Foxglove's own
JavaScript client library: tests/interop_js/live_client.mjs connects with
@foxglove/ws-protocol, subscribes to topics as they are advertised and decodes the bytes
with @foxglove/rosmsg2-serialization using the advertised ros2msg schema.

- during a realtime run of the suite at 1 kHz, what the client decodes equals the bag
  (decoded by Foxglove's MCAP reader, read_bag.mjs), message for message over the span it
  was subscribed, while a second client that stopped reading after 50 messages stays
  connected: it holds up neither the bridge nor the suite (every period is in the bag);
- the bridge subscribes to a ROS topic only while a client listens to its channel, and a
  client offering only foxglove.websocket.v1 or only foxglove.sdk.v1 is served under it.
"""
import json
import math
import subprocess
import time
from pathlib import Path

import pytest
from clutch_msgs.msg import ClutchContact

from clutch_bag.foxglove_bridge import served_url
from harness import js_command
from clutch_common.qos import SUITE_QOS
from ros_bench import TestNode

pytestmark = pytest.mark.ros

TOPICS = ('/clutch_contact', '/driveline_state')


def wait_for_url(processes, process, log=None, timeout_s=60):
    """The address the bridge logs once it serves (in log, a file, else the output of
    process): the port it got (port 0), never an assumed one."""
    def logged():
        if log is None:
            return processes.output(process)
        return log.read_text() if log.exists() else ''
    deadline = time.monotonic() + timeout_s
    while (url := served_url(logged())) is None:
        assert time.monotonic() < deadline and process.poll() is None, processes.output(process)
        time.sleep(0.05)
    return url


def start_bridge(processes, *params):
    args = ['--ros-args', '-p', 'port:=0', '-p', 'discovery_period_s:=0.1']
    for param in params:
        args += ['-p', param]
    bridge = processes.start('clutch_bag', 'foxglove_bridge', *args)
    return bridge, wait_for_url(processes, bridge)


def start_client(processes, name, url, seconds, topics, *extra):
    return processes.spawn(name, [*js_command('live_client.mjs'), url, seconds, ','.join(topics),
                                  *extra])


def client_lines(processes, proc, timeout_s=60):
    proc.wait(timeout_s)
    lines = [json.loads(line) for line in processes.output(proc).splitlines() if line.startswith('{')]
    assert proc.returncode == 0 and lines and lines[-1].get('done'), processes.output(proc)[-2000:]
    return lines[:-1], lines[-1]


@pytest.fixture(scope='module')
def live_run(tmp_path_factory):
    """A 2 s realtime run (run_suite engagement_realtime) with the bridge, one reading
    client and one that stops reading; returns the clients' messages and the bag's. The
    dynamics node's t = 0 waits for the bridge's subscriptions too (wait_for_subscribers),
    which come once the clients have subscribed to the channels: however long the bridge
    takes to discover the suite's topics, the clients see the run from its start."""
    import yaml
    from clutch_bringup import scenario as scn
    from harness import ProcessGroup
    tmp = tmp_path_factory.mktemp('live')
    scenario = yaml.safe_load(scn.resolve('engagement_realtime').read_text())
    scenario['scenario']['dynamics'] = {'wait_for_subscribers': 'recorder,thermal_node,foxglove_bridge'}
    (tmp / 'live.yaml').write_text(yaml.safe_dump(scenario))
    processes = ProcessGroup(tmp)
    try:
        # deep enough for a 10 s stall of the bridge or the reading client on a busy machine:
        # this test is about what a client decodes; losing the oldest when a client is slower
        # than the data is the documented behaviour (the stalled client's test)
        bridge, url = start_bridge(processes, 'queue_depth:=10000', 'message_backlog_size:=40000')
        reading = start_client(processes, 'client', url, 14, TOPICS)
        stalled = start_client(processes, 'stalled_client', url, 120, TOPICS, '--stall-after', 50)
        suite = processes.start('clutch_bringup', 'run_suite', tmp / 'live.yaml',
                                '--duration', '2', '--output-dir', tmp, '--name', 'run')
        assert suite.wait(90) == 0, processes.output(suite)
        received, summary = client_lines(processes, reading)
        assert processes.interrupt(bridge) == 0, processes.output(bridge)
        stalled.terminate()
        stalled.wait(10)
        stalled_received = [json.loads(line) for line in processes.output(stalled).splitlines()
                            if line.startswith('{')]
    finally:
        processes.close()
    bag = subprocess.run([*js_command('read_bag.mjs'), str(next((tmp / 'run').glob('*.mcap')))],
                         capture_output=True, text=True, timeout=120)
    assert bag.returncode == 0, bag.stderr
    recorded = [json.loads(line) for line in bag.stdout.splitlines()]
    return {'received': received, 'summary': summary, 'stalled': stalled_received,
            'recorded': recorded, 'bag': tmp / 'run'}


def by_topic(messages):
    out = {topic: [] for topic in TOPICS}
    for m in messages:
        if m['topic'] in out:
            out[m['topic']].append(m['message'])
    return out


def test_a_live_client_decodes_what_the_bag_holds_message_for_message(live_run):
    received, recorded = by_topic(live_run['received']), by_topic(live_run['recorded'])
    assert set(TOPICS) <= set(live_run['summary']['channels'])
    assert len(recorded['/driveline_state']) == 2001, 'every period in the bag'
    for topic in TOPICS:
        live, bag = received[topic], recorded[topic]
        assert len(live) > 1000, f'{topic}: {len(live)} messages reached the client'
        first = bag.index(live[0])             # the span the client was subscribed
        assert live == bag[first:first + len(live)], f'{topic}: differs from the bag'
        assert first + len(live) == len(bag), f'{topic}: the client missed the end'


def test_a_client_that_stops_reading_holds_up_nobody(live_run):
    assert len(live_run['stalled']) == 50
    # the reading client got the whole run (previous test) and the suite every period
    assert len(by_topic(live_run['recorded'])['/clutch_contact']) == 2001


@pytest.mark.parametrize('subprotocol', ['foxglove.websocket.v1', 'foxglove.sdk.v1'])
def test_the_bridge_listens_to_a_topic_only_while_a_client_does(processes, subprotocol):
    """A client that offers only one of the protocol's two names is served under it:
    foxglove.websocket.v1 (ws-protocol's own client, Lichtblick, earlier Foxglove apps) or
    foxglove.sdk.v1 (current Foxglove apps)."""
    bench = TestNode('bridge_test_publisher')
    try:
        publisher = bench.node.create_publisher(ClutchContact, 'clutch_contact', SUITE_QOS)
        bridge, url = start_bridge(processes)
        bench.spin_for(1.5)                           # the bridge has seen the topic
        assert publisher.get_subscription_count() == 0, 'subscribed with no client'
        client = start_client(processes, 'client', url, 3, ['/clutch_contact'],
                              '--subprotocol', subprotocol)
        assert bench.spin_until(lambda: publisher.get_subscription_count() == 1
                                or client.poll() is not None, 10.0) and client.poll() is None, \
            processes.output(client)
        for k in range(20):
            publisher.publish(ClutchContact(lining=f'message {k}'))
            bench.spin_for(0.01)
        received, summary = client_lines(processes, client)
        assert summary['subprotocol'] == subprotocol
        assert [m['message']['lining'] for m in received] == [f'message {k}' for k in range(20)]
        assert bench.spin_until(lambda: publisher.get_subscription_count() == 0, 10.0), \
            'still subscribed after the client left'
        assert processes.interrupt(bridge) == 0
    finally:
        bench.close()


def test_run_suite_serves_foxglove_from_the_composed_process(tmp_path, processes):
    """run_suite --foxglove-port 0: the bridge in the suite's process, on a free port that
    its log line and run_suite name."""
    suite = processes.start('clutch_bringup', 'run_suite', 'engagement_realtime',
                            '--foxglove-port', '0', '--duration', '4', '--output-dir', tmp_path,
                            '--name', 'run')
    url = wait_for_url(processes, suite, tmp_path / 'run.run' / 'composed_suite.log')
    assert url.startswith('ws://127.0.0.1:') and not url.endswith(':0')
    client = start_client(processes, 'client', url, 3, ['/clutch_contact'])
    received, _ = client_lines(processes, client)
    assert suite.wait(60) == 0, processes.output(suite)
    assert len(received) > 500 and all(m['topic'] == '/clutch_contact' for m in received)
    assert f'run_suite: Foxglove bridge on {url}' in processes.output(suite)


def test_the_shipped_layout_is_the_generated_one_and_each_plot_has_data(live_run):
    from ament_index_python.packages import get_package_share_directory
    from clutch_bag.foxglove_layout import PANELS, layout_json, series_of
    shipped = Path(get_package_share_directory('clutch_bag')) / 'config' / 'clutch_hil.foxglove-layout.json'
    assert shipped.read_text() == layout_json(), 'run docs/make_foxglove_layout.py'
    series = series_of(live_run['bag'])
    for _, paths in PANELS:
        for path, _ in paths:
            times, values = series[path]
            assert len(values) > 100 and all(math.isfinite(v) for v in values), path


def test_ctrl_c_ends_the_bridge_while_a_client_has_stopped_reading(processes):
    """64 MB for a client that stopped reading fill the sockets' buffers, so the sdk's
    stop() would wait for it for ever: the bridge still exits 0 on Ctrl-C."""
    from std_msgs.msg import String
    bench = TestNode('bridge_test_flood')
    try:
        publisher = bench.node.create_publisher(String, 'flood', SUITE_QOS)
        bridge, url = start_bridge(processes)
        stalled = start_client(processes, 'stalled_client', url, 120, ['/flood'], '--stall-after', 1)
        assert bench.spin_until(lambda: publisher.get_subscription_count() == 1, 20.0)
        big = String(data='x' * 65536)
        for _ in range(1000):
            publisher.publish(big)
            bench.spin_for(0.002)
        started = time.monotonic()
        assert processes.interrupt(bridge) == 0, processes.output(bridge)
        assert 'did not take its last messages' in processes.output(bridge)
        assert time.monotonic() - started < 5.0
        stalled.terminate()
    finally:
        bench.close()
