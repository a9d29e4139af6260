"""resimulate and every replay of a bag: the clamp_load a recorded bag holds drives the models
again, by the one replay rule (clutch_bag.recorded_commands: the dynamics node's own guard).

Same configuration as recorded => the recorded outputs, byte for byte (lockstep), with the
driver's throttle and brake (the Fig. 8 series); another lining => a different engagement
from the same commands; two sources, stale and equal stamps and rejected values are taken
as the live node takes them, by resimulate, resimulate --through-nodes and the profile
player's bag replay alike; a bag split into files replays as the unsplit one.
"""
import math
import subprocess

import numpy as np
import pytest
from rosbags.typesys import Stores, get_typestore

from clutch_bag import qos_ros, qos_yaml, schemas
from clutch_bag.bag_reader import BagReader, MessageDecoder
from clutch_bag.bag_writer import BagWriter
from clutch_bag.recorded_commands import ReplayError, TakenCommand, read_recorded_commands
from clutch_bringup import coupled
from clutch_common import cdr
from clutch_common.qos import SUITE_QOS
from clutch_dynamics.input_guard import ClampLoadGuard, GuardSettings
from clutch_dynamics.period_protocol import CouplingSettings, LockstepCoupling
from clutch_driver_input.profiles import load_profile
from harness import executable
from test_bringup_suite import run_complete

MODEL_TOPICS = {'/clock', '/driveline_state', '/clutch_contact', '/clutch_temperatures',
                '/clamp_load'}
MS = 1_000_000

def raw_messages(bag):
    out = {}
    for m in BagReader(bag, progress=False).messages(MODEL_TOPICS):
        out.setdefault(m.channel.topic, []).append(m.data)
    return out


@pytest.fixture(scope='module')
def recorded(tmp_path_factory):
    """A 1.3 s lockstep bag of the Fig. 8 series recorded by run_suite (new lining): the
    take-off, then from 1.0 s the release with the throttle closed and the brake on."""
    tmp = tmp_path_factory.mktemp('recorded')
    path = tmp / 'fig8.yaml'
    path.write_text(f'scenario:\n  duration_s: 1.3\n  profile: gkinis2019_fig8_consecutive\n'
                    f'  output_dir: {tmp}\n')
    bag, _ = run_complete(path, 'rec')
    return bag


def run_resimulate(*args):
    return subprocess.run([str(executable('clutch_bringup', 'resimulate')), *map(str, args)],
                          capture_output=True, text=True, timeout=120)


@pytest.mark.ros
def test_same_configuration_reproduces_the_recording_exactly(recorded, tmp_path):
    done = run_resimulate(recorded, '--output', tmp_path / 'again')
    assert done.returncode == 0, done.stderr
    original, again = raw_messages(recorded), raw_messages(tmp_path / 'again')
    for topic in MODEL_TOPICS:
        assert original[topic] and original[topic] == again[topic], topic
    taken = read_recorded_commands(recorded).taken       # the throttle and the brake were in it
    assert any(c.brake_torque_Nm > 0 for c in taken)
    assert any(c.engine_torque_demand_Nm is not None and c.engine_torque_demand_Nm < 0 for c in taken)


@pytest.mark.ros
def test_through_the_nodes_reproduces_the_recorded_outputs_exactly(recorded, tmp_path):
    bag = tmp_path / 'nodes'
    done = run_resimulate(recorded, '--through-nodes', '--output', bag)
    assert done.returncode == 0, done.stderr
    original, again = raw_messages(recorded), raw_messages(bag)
    for topic in MODEL_TOPICS - {'/clamp_load'}:
        assert original[topic] and original[topic] == again[topic], topic


@pytest.mark.ros
def test_worn_lining_changes_the_engagement_from_the_same_commands(recorded, tmp_path):
    done = run_resimulate(recorded, '--lining', 'worn', '--output', tmp_path / 'worn')
    assert done.returncode == 0, done.stderr
    original, worn = raw_messages(recorded), raw_messages(tmp_path / 'worn')
    assert original['/clamp_load'] == worn['/clamp_load']
    decoder = MessageDecoder()
    linings = {decoder.decode(m).lining
               for m in BagReader(tmp_path / 'worn', progress=False).messages({'/clutch_contact'})}
    assert linings == {'worn'}
    assert original['/driveline_state'][-1] != worn['/driveline_state'][-1]


# ---- the replay rule on a bag of hostile commands ---------------------------------------
#: (stamp [ms], clamp load [N], source, engine torque demand [N m] or None, brake [N m]) in
#: the order recorded
HOSTILE = [(0, 100.0, 'ecu', None, 0.0), (2, 200.0, 'ecu', 50.0, 0.0),
           (3, 9999.0, 'player', None, 0.0),          # another source
           (1, 150.0, 'ecu', None, 0.0),              # stale: older than the newest taken
           (4, 400.0, 'ecu', None, 10.0), (4, 450.0, 'ecu', -20.0, 30.0),   # equal: replaced
           (5, math.nan, 'ecu', None, 0.0), (5, 500.0, 'ecu', None, -1.0),  # rejected
           (5, 550.0, 'ecu', math.inf, 0.0),          # rejected: a non-finite demand
           (6, 20000.0, 'ecu', None, 9000.0),         # kept: the configuration clamps it
           (7, 700.0, 'player', None, 0.0), (8, 800.0, 'player', None, 0.0),
           (9, 900.0, 'player', None, 0.0)]           # 'ecu' is the most frequent source
TAKEN = [TakenCommand(0, 100.0, None, 0.0), TakenCommand(2 * MS, 200.0, 50.0, 0.0),
         TakenCommand(4 * MS, 450.0, -20.0, 30.0), TakenCommand(6 * MS, 20000.0, None, 9000.0)]


def write_command_bag(path, commands, accepted_source=None, **writer_options):
    """A bag of clamp_load commands in recorded order and, if given, a dynamics node's
    /diagnostics naming its accepted source."""
    writer = BagWriter(path, **writer_options)
    qos = qos_ros.qos_to_dict(SUITE_QOS)

    def topic(name, type_name):
        return writer.add_topic(name, type_name, schemas.full_definition(type_name),
                                qos_yaml.dump_profiles([qos]), [qos],
                                schemas.installed_type_hash(type_name))
    clamp_load = topic('/clamp_load', 'clutch_msgs/msg/ClampLoad')
    if accepted_source is not None:
        store = get_typestore(Stores.ROS2_JAZZY)
        t = store.types
        array = t['diagnostic_msgs/msg/DiagnosticArray'](
            header=t['std_msgs/msg/Header'](stamp=t['builtin_interfaces/msg/Time'](sec=0, nanosec=0),
                                            frame_id=''),
            status=[t['diagnostic_msgs/msg/DiagnosticStatus'](
                level=0, name='/dynamics_node: driveline', message='running',
                hardware_id='clutch_dynamics',
                values=[t['diagnostic_msgs/msg/KeyValue'](key='accepted source', value=accepted_source)])])
        writer.write(topic('/diagnostics', 'diagnostic_msgs/msg/DiagnosticArray'),
                     store.serialize_cdr(array, 'diagnostic_msgs/msg/DiagnosticArray'), 1)
    for i, (stamp_ms, load, source, demand, brake) in enumerate(commands):
        writer.write(clamp_load, cdr.write_clamp_load(stamp_ms * MS, load, math.nan, source, demand,
                                                      brake), 2 + i)
    writer.close()
    return path


def held_by_the_node(commands, source, periods):
    """(loads, demands, brakes) the dynamics node holds at each period start in lockstep,
    given the commands in arrival order: its own guard and period protocol."""
    guard = ClampLoadGuard(GuardSettings(max_clamp_load_N=1e6, accepted_source_id=source))
    coupling = LockstepCoupling(CouplingSettings(period_ns=MS, thermal_coupling=False), guard)
    coupling.start(0)
    for stamp_ms, load, command_source, demand, brake in commands:
        coupling.offer_clamp_load(stamp_ms * MS, load, command_source, demand, brake)
    held = [coupling.next_period(0) for _ in range(periods)]
    return ([p.clamp_load_N for p in held], [math.nan if p.engine_torque_demand_Nm is None
                                            else p.engine_torque_demand_Nm for p in held],
            [p.brake_torque_Nm for p in held])


def test_the_replay_rule_takes_what_the_dynamics_nodes_guard_takes(tmp_path):
    """Two sources, a stale stamp, equal stamps, NaN / negative / infinite values: the rule
    takes the commands the node's own guard takes, the profile player's bag profile plays
    their zero-order hold, and that is what the node holds period by period."""
    bag = write_command_bag(tmp_path / 'hostile', HOSTILE, accepted_source='ecu')
    recorded = read_recorded_commands(bag)
    assert recorded.source_id == 'ecu' and recorded.origin_ns == 0 and recorded.end_ns is None
    assert recorded.taken == TAKEN
    assert recorded.reactions['wrong_source'] == 4 and recorded.reactions['stale'] == 1
    assert recorded.reactions['non_finite'] == 2 and recorded.reactions['negative'] == 1
    profile = load_profile(bag)
    t_s = np.arange(7) * 1e-3           # lockstep computes a period once a command is stamped at its start or later
    loads, demands, brakes = held_by_the_node(HOSTILE, 'ecu', 7)
    np.testing.assert_array_equal(profile.clamp_load_at(t_s), loads)
    played_demands, played_brakes = profile.driver_inputs_at(t_s)
    np.testing.assert_array_equal(played_demands, demands)
    np.testing.assert_array_equal(played_brakes, brakes)
    np.testing.assert_array_equal(coupled.profile_loads(profile, 7), loads)


def test_the_replayed_source_is_the_recorded_nodes_else_the_most_frequent_else_named(tmp_path):
    without = write_command_bag(tmp_path / 'no_diagnostics', HOSTILE)
    assert read_recorded_commands(without).source_id == 'ecu'
    assert read_recorded_commands(without).taken == TAKEN
    recorded = write_command_bag(tmp_path / 'player', HOSTILE, accepted_source='player')
    for bag, source in ((recorded, ''), (without, 'player')):
        assert [c.stamp_ns for c in read_recorded_commands(bag, source).taken] == [3 * MS, 7 * MS, 8 * MS, 9 * MS]
    anyone = write_command_bag(tmp_path / 'any', HOSTILE, accepted_source='(any)')
    assert read_recorded_commands(anyone).source_id == ''
    with pytest.raises(ReplayError, match="source 'nobody'"):
        read_recorded_commands(without, 'nobody')


def test_a_split_bag_replays_as_the_unsplit_one(tmp_path):
    """The replay rule and the profile player's bag profile over a bag split into a file per
    chunk: the same commands, the same reactions, the same zero-order hold."""
    unsplit = write_command_bag(tmp_path / 'unsplit', HOSTILE, accepted_source='ecu')
    split = write_command_bag(tmp_path / 'split', HOSTILE, accepted_source='ecu',
                              chunk_size_bytes=256, max_bag_size_bytes=256)
    assert len(list(split.glob('*.mcap'))) >= 5
    one, several = read_recorded_commands(unsplit), read_recorded_commands(split)
    assert several.taken == one.taken == TAKEN and several.reactions == one.reactions
    assert (several.source_id, several.origin_ns) == (one.source_id, one.origin_ns)
    t_s = np.arange(10) * 1e-3
    np.testing.assert_array_equal(load_profile(split).clamp_load_at(t_s),
                                  load_profile(unsplit).clamp_load_at(t_s))


@pytest.mark.ros
def test_every_replay_path_of_a_hostile_bag_drives_the_same_run(tmp_path):
    """resimulate offline and --through-nodes (the profile player's bag replay) of the bag
    of hostile commands: the same outputs, byte for byte."""
    bag = write_command_bag(tmp_path / 'hostile', HOSTILE, accepted_source='ecu')
    args = ('--scenario', 'short_test')
    done = run_resimulate(bag, *args, '--output', tmp_path / 'offline')
    assert done.returncode == 0, done.stderr
    done = run_resimulate(bag, *args, '--through-nodes', '--output', tmp_path / 'nodes')
    assert done.returncode == 0, done.stderr
    offline, nodes = raw_messages(tmp_path / 'offline'), raw_messages(tmp_path / 'nodes')
    for topic in MODEL_TOPICS - {'/clamp_load'}:
        assert offline[topic] and offline[topic] == nodes[topic], topic


def test_bad_input_gets_a_message_not_a_traceback(tmp_path):
    done = run_resimulate(tmp_path / 'missing', '--scenario', 'short_test',
                          '--output', tmp_path / 'out')
    assert done.returncode == 1
    assert 'no such file' in done.stderr and 'Traceback' not in done.stderr
    done = run_resimulate(tmp_path / 'missing')
    assert done.returncode == 2 and 'give one with --scenario' in done.stderr
