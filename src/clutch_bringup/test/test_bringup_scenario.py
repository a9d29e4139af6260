"""Scenario loader and the scenario -> node parameters / coupled.simulate mapping."""
import ast
import importlib.util
import subprocess
from pathlib import Path

import pytest
import yaml

from clutch_bringup import scenario as scn

LAUNCH_FILE = Path(__file__).resolve().parents[1] / 'launch/engagement.launch.py'


def write(tmp_path, text, name='s.yaml'):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_shipped_scenarios_load_and_differ_only_where_they_should():
    names = scn.shipped_scenarios()
    assert {'engagement_new', 'engagement_worn', 'engagement_realtime', 'short_test'} <= set(names)
    new, worn = scn.load_scenario('engagement_new'), scn.load_scenario('engagement_worn')
    assert (new.lining, worn.lining) == ('new', 'worn')
    assert new.time_mode == worn.time_mode == 'lockstep'
    assert scn.load_scenario('engagement_realtime').time_mode == 'realtime'
    assert new.periods == 1000 and new.period_ns == 1_000_000


def test_mapping_is_one_source_for_nodes_and_offline(tmp_path):
    path = write(tmp_path, 'scenario:\n  lining: worn\n  duration_s: 0.25\n  publish_rate_hz: 500\n'
                           '  thermal_coupling: false\n  lining_temperature_C: 35.0\n'
                           '  dynamics: {engine_mean_torque_Nm: 120.0}\n'
                           '  thermal: {ambient_temperature_C: 30.0}\n')
    s = scn.load_scenario(path)
    nodes = {name: p for (_, _, name), p in scn.node_parameters(s, tmp_path / 'bag').items()}
    assert set(nodes) == {'recorder', 'thermal_node', 'dynamics_node', 'profile_player'}
    assert nodes['dynamics_node']['engine_mean_torque_Nm'] == 120.0
    assert nodes['dynamics_node']['publish_rate_hz'] == 500.0
    assert nodes['dynamics_node']['default_lining_temperature_C'] == 35.0
    assert nodes['thermal_node']['period_s'] == nodes['profile_player']['period_s'] == 0.002
    assert nodes['thermal_node']['ambient_temperature_C'] == 30.0
    assert nodes['recorder']['output'] == str(tmp_path / 'bag')
    offline = scn.simulate_arguments(s)
    assert offline['dynamics_overrides'] == {'engine_mean_torque_Nm': 120.0}
    assert offline['thermal_overrides']['ambient_temperature_C'] == 30.0
    assert (offline['lining'], offline['period_ns'], offline['thermal_coupling'],
            offline['lining_temperature_C']) == ('worn', 2_000_000, False, 35.0)
    assert len(scn.clamp_loads(s)) == s.periods == 125



def test_a_plain_offline_run_is_the_default_scenarios_run(tmp_path):
    """The offline API's defaults are the nodes': coupled.simulate given only the commands
    is the run of a default scenario (thermal coupling every 10 ms, the nodes' thermal
    overrides), message for message, and a default lockstep bag equals that run byte for
    byte (test_bringup_suite)."""
    from clutch_bringup import coupled
    from clutch_bringup.suite_messages import expected_bytes
    from clutch_common.time_base import THERMAL_COUPLING_PERIOD_S
    s = scn.load_scenario(write(tmp_path, 'scenario:\n  duration_s: 0.3\n'))
    assert s.thermal_coupling_period_s == THERMAL_COUPLING_PERIOD_S and s.coupling_periods == 10
    commands = dict(clamp_loads_N=scn.clamp_loads(s), **scn.driver_inputs(s))
    plain = coupled.simulate(**commands)
    assert plain.coupling_periods == 10
    assert expected_bytes(plain) == expected_bytes(coupled.simulate(**commands, **scn.simulate_arguments(s)))

def test_the_recorder_block_splits_the_bag_through_run_suite_and_launch(tmp_path):
    """max_bag_duration_s / max_bag_size_bytes reach the recorder in the params file that
    run_suite and the launch file both give the nodes (write_run_files), duration as a float
    (a YAML 600 is an integer, which the recorder's double parameter would refuse)."""
    from clutch_bringup.suite import write_run_files
    s = scn.load_scenario(write(tmp_path, 'scenario:\n  recorder: {max_bag_duration_s: 600, '
                                          'max_bag_size_bytes: 1000000000, flush_period_s: 2}\n'))
    params_file = write_run_files(s, tmp_path / 'bag', tmp_path / 'bag.run')
    recorder = yaml.safe_load(params_file.read_text())['/recorder']['ros__parameters']
    assert recorder['max_bag_duration_s'] == 600.0 and isinstance(recorder['max_bag_duration_s'], float)
    assert recorder['max_bag_size_bytes'] == 1_000_000_000
    assert isinstance(recorder['flush_period_s'], float)


def test_run_suite_takes_a_split_bag_as_finalized_once_every_file_is_listed(tmp_path):
    """A killed recorder's split bag has a metadata.yaml of its closed files and one file
    it does not list: not finalized (run_suite then says the recorder left no finalized bag)."""
    from clutch_bag.bag_writer import BagWriter
    from clutch_bringup.suite import Suite
    writer = BagWriter(tmp_path / 'bag', chunk_size_bytes=4096, max_bag_size_bytes=4096)
    topic = writer.add_topic('/chatter', 'std_msgs/msg/String', 'string data\n')
    for k in range(400):
        writer.write(topic, b'\0\1\0\0\3\0\0\0hi\0\0', k)
    writer.close()
    assert writer.file_count > 2
    suite = Suite(scn.load_scenario('short_test'), tmp_path / 'bag', tmp_path / 'bag.run')
    assert suite.bag_counts() == {'/chatter': 400}
    (tmp_path / 'bag' / f'bag_{writer.file_count}.mcap').write_bytes(b'\x89MCAP0\r\n')
    assert suite.bag_counts() == {}


def test_scenario_text_loads_back_to_the_same_scenario(tmp_path):
    s = scn.load_scenario('engagement_worn', duration_s=0.2)
    copy = write(tmp_path, scn.scenario_text(s), 'copy.yaml')
    again = scn.load_scenario(copy)
    assert {k: getattr(again, k) for k in scn.TOP_KEYS} == {k: getattr(s, k) for k in scn.TOP_KEYS}


def test_external_controller_has_no_profile_player(tmp_path):
    s = scn.load_scenario(write(tmp_path, 'scenario:\n  controller: external\n'
                                          '  controller_source_id: my_ecu\n'))
    nodes = {name: p for (_, _, name), p in scn.node_parameters(s, tmp_path / 'b').items()}
    assert 'profile_player' not in nodes
    assert nodes['dynamics_node']['accepted_source_id'] == 'my_ecu'


def test_the_foxglove_port_reaches_the_bridge(tmp_path):
    """foxglove_port (default 8765) is the bridge's port; run_suite --foxglove-port sets it
    and implies --foxglove."""
    from clutch_bringup.run_suite import build_parser, load
    assert scn.load_scenario('engagement_realtime').foxglove_port == 8765
    s = load(build_parser().parse_args(['engagement_realtime', '--foxglove-port', '0']))
    assert s.foxglove and s.foxglove_port == 0
    nodes = {name: p for (_, _, name), p in scn.node_parameters(s, tmp_path / 'bag').items()}
    assert nodes['foxglove_bridge'] == {'port': 0}


@pytest.mark.parametrize('text, key, problem', [
    ('scenario:\n  lining: old\n', 'lining', 'must be new, worn'),
    ('scenario:\n  time_mode: fast\n', 'time_mode', 'must be one of realtime, lockstep'),
    ('scenario:\n  duration_s: -1\n', 'duration_s', 'must be in'),
    ('scenario:\n  duration_s: soon\n', 'duration_s', 'must be a number'),
    ('scenario:\n  publish_rate_hz: 3000\n', 'publish_rate_hz', 'whole number of nanoseconds'),
    ('scenario:\n  colour: red\n', 'colour', 'unknown key'),
    ('scenario:\n  dynamics: {warp_factor: 9}\n', 'dynamics.warp_factor', 'unknown parameter'),
    ('scenario:\n  profile: missing.csv\n', 'profile', 'no such file'),
    ('scenario:\n  thermal_coupling: maybe\n', 'thermal_coupling', 'true or false'),
    ('scenario:\n  recorder: {max_bag_duration_s: -60}\n', 'recorder.max_bag_duration_s', 'must be in'),
    ('scenario:\n  recorder: {max_bag_size_bytes: 1.5}\n', 'recorder.max_bag_size_bytes',
     'must be an integer'),
    ('scenario:\n  foxglove_port: 70000\n', 'foxglove_port', 'must be in [0, 65535]'),
    ('scenario:\n  lookahead_periods: 2000\n', 'lookahead_periods',
     'must be in [1, 1000] (the range of profile_player parameter lookahead_periods)'),
    ('scenario:\n  dynamics: {integration_method: euler}\n', 'dynamics.integration_method',
     'must be one of dop853, rk4'),
    ('scenario:\n  dynamics: {realtime_priority: 2.0}\n', 'dynamics.realtime_priority',
     'must be an integer'),
    ('scenario:\n  dynamics: {wait_for_subscribers: 5}\n', 'dynamics.wait_for_subscribers',
     'must be a string'),
    ('scenario:\n  dynamics: {time_mode: lockstep}\n', 'dynamics.time_mode',
     "set by the scenario's top-level keys"),
    ('scenario:\n  recorder: {compression: gzip}\n', 'recorder.compression', 'must be one of lz4, none, zstd'),
    ('lining: new\n', 'scenario', 'top-level key "scenario"'),
    ('scenario: [1, 2\n', '', 'not valid YAML'),
])
def test_loader_errors_name_file_key_and_problem(tmp_path, text, key, problem):
    path = write(tmp_path, text)
    with pytest.raises(scn.ScenarioError) as caught:
        scn.load_scenario(path)
    assert caught.value.key == key
    assert problem in str(caught.value)
    assert str(path) in str(caught.value)


MAPPINGS = {'dynamics': scn.dynamics_parameters, 'thermal': scn.thermal_parameters,
            'recorder': lambda s: scn.recorder_parameters(s, Path('bag'))}


@pytest.mark.parametrize('block', sorted(scn.BLOCKS))
def test_every_parameter_of_a_node_is_in_its_block_or_set_by_the_scenario(tmp_path, block):
    """The block takes every parameter of the node's table but those the scenario sets
    (so a new node parameter is a scenario parameter too), each typed as the node takes it;
    what the scenario sets is a parameter the node has."""
    node, table, set_above = scn.BLOCKS[block]
    names = {p.name for p in table}
    mapped = MAPPINGS[block](scn.load_scenario('short_test'))
    assert set(set_above) <= set(mapped) <= names
    assert set(scn.block_keys(block)) == names - set(set_above)
    # every block parameter at a value of its range (its lower end) reaches the node, typed
    values = {p.name: p.default if p.low is None else p.low
              for p in table if p.name in scn.block_keys(block)}
    s = scn.load_scenario(write(tmp_path, yaml.safe_dump({'scenario': {block: values}})))
    mapped = MAPPINGS[block](s)
    assert {name: mapped[name] for name in values} == values
    assert all(type(mapped[name]) is type(table[name].default) for name in values)


def test_the_profile_players_parameters_are_its_own():
    from clutch_driver_input.node_parameters import PARAMETERS
    s = scn.load_scenario('short_test')
    assert set(scn.profile_player_parameters(s)) <= {p.name for p in PARAMETERS}


def test_the_nodes_physics_parameters_are_the_offline_simulations(tmp_path):
    """The node parameters that are model parameters (DrivelineParameters, ThermalParameters
    fields) are exactly those the offline simulation gets from the scenario too, the thermal
    ones with the thermal node's defaults; the dynamics block's others reach the node only."""
    from dataclasses import fields
    from clutch_dynamics.parameters import DrivelineParameters
    from clutch_thermal.parameters import ThermalParameters
    dynamics = {p.name for p in scn.BLOCKS['dynamics'][1]}
    assert dynamics & {f.name for f in fields(DrivelineParameters)} == set(scn.DRIVELINE_OVERRIDES)
    thermal_table = scn.BLOCKS['thermal'][1]
    thermal = {p.name for p in thermal_table} - {'lining'}
    assert thermal & {f.name for f in fields(ThermalParameters)} == set(scn.THERMAL_DEFAULTS)
    assert scn.THERMAL_DEFAULTS == {name: thermal_table[name].default for name in scn.THERMAL_DEFAULTS}
    s = scn.load_scenario(write(tmp_path, 'scenario:\n  dynamics: {integration_method: rk4, '
                                          'max_catch_up_periods: 3, grade_rad: 0}\n'))
    assert scn.simulate_arguments(s)['dynamics_overrides'] == {'integration_method': 'rk4', 'grade_rad': 0.0}
    assert scn.dynamics_parameters(s)['max_catch_up_periods'] == 3


RANGED = [(block, p) for block, (_, table, _) in sorted(scn.BLOCKS.items()) for p in table
          if p.low is not None and p.name in scn.block_keys(block)]


@pytest.mark.parametrize('block, parameter', RANGED, ids=[f'{b}.{p.name}' for b, p in RANGED])
def test_a_block_value_the_node_would_refuse_is_refused_with_the_nodes_range(tmp_path, block, parameter):
    node = scn.BLOCKS[block][0]
    for value in (parameter.low - 1, parameter.high + 1):
        path = write(tmp_path, yaml.safe_dump({'scenario': {block: {parameter.name: value}}}))
        with pytest.raises(scn.ScenarioError) as caught:
            scn.load_scenario(path)
        assert caught.value.key == f'{block}.{parameter.name}'
        assert (f'must be in [{parameter.low}, {parameter.high}] (the range of {node} parameter '
                f'{parameter.name})') in str(caught.value)


def test_unknown_scenario_name_lists_the_shipped_ones():
    with pytest.raises(scn.ScenarioError, match='shipped: .*engagement_new'):
        scn.load_scenario('no_such_scenario')


def test_runner_reports_a_bad_scenario_without_traceback(tmp_path):
    from harness import executable
    path = write(tmp_path, 'scenario:\n  time_mode: fast\n')
    done = subprocess.run([str(executable('clutch_bringup', 'run_suite')), str(path)],
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 2
    assert 'time_mode: must be one of' in done.stderr and 'Traceback' not in done.stderr


def test_launch_file_parses_and_uses_the_runners_mapping():
    tree = ast.parse(LAUNCH_FILE.read_text())
    calls = {node.func.attr for node in ast.walk(tree)
             if isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute)}
    assert {'load_scenario', 'node_parameters'} <= calls
    assert any(isinstance(n, ast.FunctionDef) and n.name == 'generate_launch_description'
               for n in ast.walk(tree))
    # one naming rule: the launch file names its bag with run_suite's run_names, no other
    names = {node.id for node in ast.walk(tree) if isinstance(node, ast.Name)}
    assert 'run_names' in names and 'run_label' not in calls and 'datetime' not in names


def test_run_suite_and_launch_name_a_bag_by_the_values_of_the_overrides(tmp_path):
    """The README's rule: engagement_new-worn-realtime-<stamp> (was lining_worn-time_mode_realtime)."""
    from datetime import datetime
    from clutch_bringup.suite import run_names
    now = datetime(2026, 12, 22, 4, 0, 0)
    s = scn.load_scenario('engagement_new', lining='worn', time_mode='realtime')
    bag_dir, run_dir = run_names(s, now=now)
    assert bag_dir.name == 'engagement_new-worn-realtime-20261222-040000'
    assert run_dir.name == bag_dir.name + '.run'
    s = scn.load_scenario('engagement_new', namespace='/rig1', profile='hurried_takeoff')
    assert run_names(s, now=now)[0].name == 'engagement_new-hurried_takeoff-rig1-20261222-040000'
    assert run_names(scn.load_scenario('engagement_new'), now=now)[0].name == \
        'engagement_new-20261222-040000'


@pytest.mark.skipif(importlib.util.find_spec('launch') is None or
                    importlib.util.find_spec('launch_ros') is None,
                    reason='ROS 2 launch / launch_ros are not installed (PyPI path)')
def test_launch_description_builds():
    spec = importlib.util.spec_from_file_location('engagement_launch', LAUNCH_FILE)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    assert module.generate_launch_description().entities
