"""Scenario loader and the scenario -> node parameters / coupled.simulate mapping."""
import ast
import importlib.util
import subprocess
from pathlib import Path

import pytest

from clutch_bringup import scenario as scn

LAUNCH_FILE = Path(__file__).resolve().parents[1] / 'src/clutch_bringup/launch/engagement.launch.py'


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
    ('scenario:\n  time_mode: fast\n', 'time_mode', 'must be one of lockstep, realtime'),
    ('scenario:\n  duration_s: -1\n', 'duration_s', 'must be in'),
    ('scenario:\n  duration_s: soon\n', 'duration_s', 'must be a number'),
    ('scenario:\n  publish_rate_hz: 3000\n', 'publish_rate_hz', 'whole number of nanoseconds'),
    ('scenario:\n  colour: red\n', 'colour', 'unknown key'),
    ('scenario:\n  dynamics: {warp_factor: 9}\n', 'dynamics.warp_factor', 'unknown parameter'),
    ('scenario:\n  profile: missing.csv\n', 'profile', 'no such file'),
    ('scenario:\n  thermal_coupling: maybe\n', 'thermal_coupling', 'true or false'),
    ('scenario:\n  foxglove_port: 70000\n', 'foxglove_port', 'must be in [0, 65535]'),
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


def test_unknown_scenario_name_lists_the_shipped_ones():
    with pytest.raises(scn.ScenarioError, match='shipped: .*engagement_new'):
        scn.load_scenario('no_such_scenario')


def test_runner_reports_a_bad_scenario_without_traceback(tmp_path):
    from conftest import executable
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


@pytest.mark.skipif(importlib.util.find_spec('launch') is None or
                    importlib.util.find_spec('launch_ros') is None,
                    reason='ROS 2 launch / launch_ros are not installed (PyPI path)')
def test_launch_description_builds():
    spec = importlib.util.spec_from_file_location('engagement_launch', LAUNCH_FILE)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    assert module.generate_launch_description().entities
