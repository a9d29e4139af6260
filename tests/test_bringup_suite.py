"""End to end: run_suite starts the node suite, records a bag, stops cleanly.

Lockstep: every driveline_state / clutch_contact / clutch_temperatures / /clock message of
the bag is byte for byte (header stamps included) the offline coupled simulation's, and
two runs are identical. The same run with its bag split into files (max_bag_size_bytes):
the same messages, the same report, and each file opens alone in rosbags, mcap-ros2-support
and Foxglove's decoders. Realtime: wall-clock pace with an external controller. Ctrl-C and
a crashed node: finalized bag, no orphans, the failing node named.
"""
import json
import os
import signal
import subprocess
import sys
import time
from collections import Counter
from pathlib import Path

import pytest
import yaml
from rosbags.highlevel import AnyReader
from rosbags.rosbag2 import Reader

from clutch_bag.bag_reader import BagReader, MessageDecoder
from clutch_bringup import coupled
from clutch_bringup import scenario as scn
from clutch_bringup.suite_messages import expected_bytes
from clutch_common import cdr, middleware
from harness import executable, js_command
from ros_bench import OrdinaryController, stamp_ns

pytestmark = pytest.mark.ros

MODEL_TOPICS = ('/clock', '/driveline_state', '/clutch_contact', '/clutch_temperatures')


def write_scenario(tmp_path, name, **values):
    lines = ''.join(f'  {k}: {v}\n' for k, v in values.items())
    path = tmp_path / f'{name}.yaml'
    path.write_text(f'scenario:\n  profile: gkinis2019_fig2\n  output_dir: {tmp_path}\n{lines}')
    return path


def start_runner(scenario_path, name, *args):
    log = open(Path(scenario_path).parent / f'{name}.runner.log', 'w+')
    proc = subprocess.Popen([str(executable('clutch_bringup', 'run_suite')), str(scenario_path),
                             '--name', name, *args], stdout=log, stderr=subprocess.STDOUT,
                            stdin=subprocess.DEVNULL, start_new_session=True)
    proc.log = log
    return proc


def run_complete(scenario_path, name, *args):
    """Run the suite to the end (exit 0: every period of the scenario is in the bag)."""
    code, output = finish(start_runner(scenario_path, name, *args))
    assert code == 0, output
    return Path(scenario_path).parent / name, output


def finish(proc, timeout=90):
    """Wait for the runner; on timeout Ctrl-C it (it stops its nodes), then kill it."""
    try:
        proc.wait(timeout)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGINT)
        try:
            proc.wait(60)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    proc.log.seek(0)
    return proc.returncode, proc.log.read()


def raw_messages(bag, topics):
    """CDR bytes per topic; /clock without its repeats: while lockstep waits for clamp_load
    the last time is repeated every CLOCK_REPEAT_S of wall time (for a late or restarted
    player), so how many repeats a run holds depends on the machine, not on the model."""
    out = {t: [] for t in topics}
    for m in BagReader(bag, progress=False).messages(set(topics)):
        messages = out[m.channel.topic]
        if not (m.channel.topic == '/clock' and messages and messages[-1] == m.data):
            messages.append(m.data)
    return out


def suite_processes(run_dir):
    """PIDs of processes started for this run (their command line names its params file)."""
    marker = str(run_dir / 'params.yaml')
    found = []
    for entry in Path('/proc').iterdir():
        if entry.name.isdigit():
            try:
                if marker in (entry / 'cmdline').read_bytes().decode(errors='replace'):
                    found.append(int(entry.name))
            except OSError:
                pass
    return found


def shm_files_of(pids):
    """The /dev/shm files that these processes have mapped or open (Fast DDS's segments, its
    lock files, semaphores)."""
    names = set()
    for pid in pids:
        try:
            with open(f'/proc/{pid}/maps') as maps:
                names.update(line.split('/dev/shm/')[1].split(' (deleted)')[0].strip()
                             for line in maps if '/dev/shm/' in line)
            for fd in os.listdir(f'/proc/{pid}/fd'):
                target = os.readlink(f'/proc/{pid}/fd/{fd}')
                if target.startswith('/dev/shm/'):
                    names.add(target[len('/dev/shm/'):].split(' (deleted)')[0])
        except OSError:
            continue
    return names


def node_pid(run_dir, executable_name, timeout=60):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        for pid in suite_processes(run_dir):
            try:
                if executable_name in Path(f'/proc/{pid}/cmdline').read_bytes().decode():
                    return pid
            except OSError:
                pass
        time.sleep(0.1)
    raise AssertionError(f'{executable_name} of {run_dir} never started')


def wait_for_log(path, text, timeout=90):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if path.exists() and text in path.read_text(errors='replace'):
            return
        time.sleep(0.1)
    raise AssertionError(f'{text!r} never appeared in {path}')


@pytest.fixture(scope='module')
def lockstep_runs(tmp_path_factory):
    """Two runs of a 0.3 s lockstep scenario, and its offline simulation."""
    tmp = tmp_path_factory.mktemp('lockstep')
    path = write_scenario(tmp, 'short', duration_s=0.3, time_mode='lockstep', lining='new')
    # one run composed (the default), one in separate processes: the same bag
    outputs = [run_complete(path, 'run1'), run_complete(path, 'run2', '--separate')]
    s = scn.load_scenario(path)
    result = coupled.simulate(scn.clamp_loads(s), **scn.simulate_arguments(s))
    return outputs, result


def test_lockstep_bag_equals_the_offline_simulation_exactly(lockstep_runs):
    (bag, output), _ = lockstep_runs[0]
    result = lockstep_runs[1]
    assert f'bag {bag}' in output
    recorded = raw_messages(bag, MODEL_TOPICS)
    for topic, messages in expected_bytes(result).items():
        # every period; /clock once per thermal coupling block (10 ms) and at the end
        assert len(recorded[topic]) == len(messages) == (31 if topic == '/clock' else 301), topic
        for k, (data, expected) in enumerate(zip(recorded[topic], messages)):
            assert data == expected, f'{topic}[{k}]: the recorded CDR bytes differ'


def test_two_lockstep_runs_record_identical_messages(lockstep_runs):
    """Composed and separate: every message of the run's periods is the same, byte for
    byte (the player's commands beyond the end, its look-ahead and its final release,
    depend on when it was stopped)."""
    (bag1, _), (bag2, _) = lockstep_runs[0]
    topics = MODEL_TOPICS + ('/clamp_load',)
    first, second = raw_messages(bag1, topics), raw_messages(bag2, topics)
    for commands in (first, second):
        commands['/clamp_load'] = [m for m in commands['/clamp_load']
                                   if cdr.read_clamp_load(m).stamp_ns < 300 * 1_000_000]
    for topic in topics:
        assert first[topic] and first[topic] == second[topic], topic


def test_lockstep_bag_is_readable_by_rosbags(lockstep_runs):
    (bag, _), _ = lockstep_runs[0]
    with AnyReader([bag]) as reader:
        connections = [c for c in reader.connections if c.topic == '/clutch_contact']
        stamps = [reader.deserialize(raw, c.msgtype).header.stamp.nanosec
                  for c, _, raw in reader.messages(connections=connections)]
    assert stamps[:3] == [0, 1_000_000, 2_000_000]


@pytest.fixture(scope='module')
def split_run(lockstep_runs, tmp_path_factory):
    """The lockstep scenario of lockstep_runs with the recorder splitting its bag every
    64 KiB: (split bag, the unsplit bag of the composed run)."""
    tmp = tmp_path_factory.mktemp('split')
    path = write_scenario(tmp, 'short', duration_s=0.3, time_mode='lockstep', lining='new',
                          recorder='{max_bag_size_bytes: 65536}')
    bag, _ = run_complete(path, 'split')
    return bag, lockstep_runs[0][0][0]


def split_files(bag):
    info = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    return info, [bag / name for name in info['relative_file_paths']]


def test_a_split_lockstep_bag_holds_the_unsplit_bags_messages(split_run):
    """Every file listed with its own start, duration and count; the model's and the
    player's messages byte for byte those of the unsplit run (log times are receive times:
    in order across the files)."""
    split, unsplit = split_run
    info, files = split_files(split)
    assert len(files) >= 3 and sorted(split.glob('*.mcap')) == sorted(files)
    log_times = []
    for entry, path in zip(info['files'], files):
        times = [m.log_time_ns for m in BagReader(path, progress=False).messages()]
        assert entry['message_count'] == len(times)
        assert entry['starting_time']['nanoseconds_since_epoch'] == min(times)
        assert entry['duration']['nanoseconds'] == max(times) - min(times)
        log_times += times
    assert log_times == sorted(log_times) and info['message_count'] == len(log_times)
    topics = MODEL_TOPICS + ('/clamp_load',)
    first, second = raw_messages(split, topics), raw_messages(unsplit, topics)
    for commands in (first, second):
        commands['/clamp_load'] = [m for m in commands['/clamp_load']
                                   if cdr.read_clamp_load(m).stamp_ns < 300 * 1_000_000]
    for topic in topics:
        assert first[topic] and first[topic] == second[topic], topic


def test_a_split_bags_report_equals_the_unsplit_ones(split_run):
    reports = []
    for bag in split_run:
        done = subprocess.run([str(executable('clutch_bag', 'inspect')), 'report', str(bag),
                               '--json', '--no-progress'], capture_output=True, text=True, timeout=60)
        assert done.returncode == 0 and not done.stderr, done.stderr
        reports.append(json.loads(done.stdout))
    assert reports[0] == reports[1] and reports[0]['friction_work_J'] > 0


def test_each_file_of_a_split_bag_opens_alone_and_rosbags_reads_them_all(split_run):
    """rosbags (one file, and the whole directory), mcap-ros2-support and Foxglove's
    JavaScript decoders: each file gives its messages (topic, log time, the bytes or the
    decoded header stamp) as clutch_bag reads them."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory    # (mcap_ros2.reader is deprecated)
    split, _ = split_run
    decoder = MessageDecoder()
    foxglove = js_command('read_bag.mjs')

    def stamp(header):
        return None if header is None else (header['sec'], header['nanosec'])
    whole = []
    for path in split_files(split)[1]:
        ours = [(m.channel.topic, m.log_time_ns, m.data, getattr(decoder.decode(m), 'header', None))
                for m in BagReader(path, progress=False).messages()]
        whole += ours
        stamps = Counter((topic, t, None if h is None else (h.stamp.sec, h.stamp.nanosec))
                         for topic, t, _, h in ours)
        with Reader(path) as reader:
            assert sorted((c.topic, t, bytes(d)) for c, t, d in reader.messages()) == \
                sorted((topic, t, data) for topic, t, data, _ in ours), path
        with open(path, 'rb') as f:
            ros2 = Counter((channel.topic, message.log_time,
                            (msg.header.stamp.sec, msg.header.stamp.nanosec)
                            if hasattr(msg, 'header') else None)
                           for _, channel, message, msg in make_reader(
                               f, decoder_factories=[DecoderFactory()]).iter_decoded_messages())
        assert ros2 == stamps, path
        done = subprocess.run([*foxglove, str(path)], capture_output=True, text=True, timeout=120)
        assert done.returncode == 0, done.stderr
        lines = [json.loads(line) for line in done.stdout.splitlines()]
        assert Counter((line['topic'], int(line['log_time']),
                        stamp((line['message'].get('header') or {}).get('stamp')))
                       for line in lines) == stamps, path
    with Reader(split) as reader:
        assert [(c.topic, t, bytes(d)) for c, t, d in reader.messages()] == \
            [(topic, t, data) for topic, t, data, _ in whole]


def test_realtime_runs_at_wall_clock_pace_with_an_ordinary_controller(tmp_path):
    """A controller written the ordinary way (a timer, stamps from its node's clock, no
    use_sim_time) drives the realtime suite: its commands are accepted, not 'future'."""
    path = write_scenario(tmp_path, 'rt', duration_s=3.0, time_mode='realtime',
                          controller='external', controller_source_id='test_controller')
    controller = OrdinaryController('test_controller', lambda t_s: 2500.0, rate_hz=100.0)
    try:
        proc = start_runner(path, 'rt')
        controller.spin_while(lambda: proc.poll() is None)
    finally:
        controller.close()
    code, output = finish(proc)
    assert code == 0, output
    decoder = MessageDecoder()
    contacts = [(m.log_time_ns, decoder.decode(m))
                for m in BagReader(tmp_path / 'rt', progress=False).messages({'/clutch_contact'})]
    assert len(contacts) == 3001, 'every period of the 3 s run is in the bag'
    (wall0, first), (wall1, last) = contacts[0], contacts[-1]
    sim_span_ns = stamp_ns(last.header) - stamp_ns(first.header)
    assert 0.8 < sim_span_ns / (wall1 - wall0) < 1.25, 'realtime: simulated ~ wall time'
    assert abs(first.header.stamp.sec - time.time()) < 60, 'stamps are on the system clock'
    assert last.clamp_load == 2500.0, "the controller's clamp load is in use"


#: composed: the process whose log shows the dynamics node's lines
DYNAMICS_LOG = {'true': 'composed_suite.log', 'false': 'dynamics_node.log'}


@pytest.mark.parametrize('composed', ['true', 'false'])
def test_ctrl_c_leaves_a_finalized_bag_and_no_orphans(tmp_path, composed):
    path = write_scenario(tmp_path, 'long', duration_s=30.0, time_mode='lockstep', composed=composed)
    proc = start_runner(path, 'cut')
    run_dir = tmp_path / 'cut.run'
    wait_for_log(run_dir / DYNAMICS_LOG[composed], 'peers matched')
    time.sleep(1.0)
    os.killpg(proc.pid, signal.SIGINT)
    code, output = finish(proc, timeout=60)
    assert code == 130, output
    assert (tmp_path / 'cut' / 'metadata.yaml').is_file()
    with AnyReader([tmp_path / 'cut']) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
    assert counts['/driveline_state'] > 10
    assert suite_processes(run_dir) == []


@pytest.mark.parametrize('composed', ['true', 'false'])
def test_a_killed_runner_leaves_no_nodes_behind(tmp_path, composed):
    path = write_scenario(tmp_path, 'orphans', duration_s=30.0, time_mode='lockstep', composed=composed)
    proc = start_runner(path, 'orphans')
    run_dir = tmp_path / 'orphans.run'
    wait_for_log(run_dir / DYNAMICS_LOG[composed], 'peers matched')
    held = shm_files_of([proc.pid, *suite_processes(run_dir)])
    assert any(name.startswith('fastrtps_') for name in held), held      # a file to look for
    os.killpg(proc.pid, signal.SIGKILL)
    finish(proc)
    deadline = time.monotonic() + 30
    while suite_processes(run_dir) and time.monotonic() < deadline:
        time.sleep(0.2)
    assert suite_processes(run_dir) == []
    assert (tmp_path / 'orphans' / 'metadata.yaml').is_file(), 'the recorder finalized the bag'
    # nothing of the runner (killed) or of its nodes stays in /dev/shm as a dead process's
    # file: the nodes, told by the runner's death, exit and remove what the dead left (the
    # last of them by a cleaner that waits for the others to end); files of live processes
    # that the nodes had open, e.g. a port they wrote to, may stay
    def left():
        stale = set(middleware.stale_files())
        return sorted(name for name in held if name in stale)
    deadline = time.monotonic() + 10
    while left() and time.monotonic() < deadline:
        time.sleep(0.2)
    assert left() == []


def test_a_killed_node_fails_the_run_and_is_named(tmp_path):
    path = write_scenario(tmp_path, 'crash', duration_s=30.0, time_mode='lockstep', composed='false')
    proc = start_runner(path, 'crash')
    run_dir = tmp_path / 'crash.run'
    wait_for_log(run_dir / 'dynamics_node.log', 'peers matched')
    os.kill(node_pid(run_dir, 'thermal_node'), signal.SIGKILL)
    code, output = finish(proc, timeout=60)
    assert code == 1
    assert 'FAILED thermal_node' in output and 'killed by SIGKILL' in output
    assert (tmp_path / 'crash' / 'metadata.yaml').is_file()
    assert suite_processes(run_dir) == []
