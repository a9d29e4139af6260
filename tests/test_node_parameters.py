"""One parameter table per node: --help lists it, --example-params prints the example params
file the package ships (so the shipped file cannot drift from the node), the nodes'
defaults agree on the time base (16.2: realtime everywhere, no node assumes lockstep), and
an integer given for a float parameter is that double (at start and at run time, ranges
kept)."""
import subprocess

import pytest
import yaml
from rcl_interfaces.msg import ParameterType
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient

from harness import executable
from ros_bench import TestNode

NODES = [('clutch_dynamics', 'dynamics_node', 'dynamics.yaml'),
         ('clutch_thermal', 'thermal_node', 'thermal_node.yaml'),
         ('clutch_driver_input', 'profile_player', 'profile_player.yaml'),
         ('clutch_bag', 'recorder', 'recorder.yaml'),
         ('clutch_bag', 'foxglove_bridge', 'foxglove_bridge.yaml')]


def run(package, name, *args):
    return subprocess.run([str(executable(package, name)), *args], capture_output=True, text=True,
                          timeout=60)


@pytest.mark.parametrize('package, name, config', NODES)
def test_the_shipped_example_params_file_is_the_nodes_own(package, name, config):
    shipped = executable(package, name).parents[2] / 'share' / package / 'config' / config
    printed = run(package, name, '--example-params')
    assert printed.returncode == 0, printed.stderr
    assert printed.stdout == shipped.read_text(), (
        f'{shipped} differs from `{name} --example-params`; regenerate it: '
        f'{name} --example-params > src/{package}/config/{config}')
    assert list(yaml.safe_load(printed.stdout)) == [name]


@pytest.mark.parametrize('package, name, config', NODES + [('clutch_bag', 'player', None),
                                                            ('clutch_bringup', 'composed_suite', None)])
def test_help_lists_every_parameter_and_exits_0(package, name, config):
    done = run(package, name, '--help')
    assert done.returncode == 0 and 'Traceback' not in done.stderr
    assert 'exit codes: 0 done or stopped' in done.stdout
    if config:
        listed = yaml.safe_load(run(package, name, '--example-params').stdout)[name]['ros__parameters']
        for parameter in listed:
            assert f'  {parameter} (default' in done.stdout, parameter


@pytest.mark.parametrize('package, name, config', NODES + [('clutch_bag', 'player', None),
                                                            ('clutch_bringup', 'composed_suite', None)])
def test_ros_arguments_rcl_cannot_parse_exit_2_with_one_line(package, name, config):
    """`-p name:=` (no value) made every node print rclpy's RCLInvalidROSArgsError traceback."""
    done = run(package, name, '--ros-args', '-p', 'wait_for_subscriber:=')
    assert done.returncode == 2 and 'Traceback' not in done.stderr, done.stderr
    assert done.stderr.strip() == (f"{name}: error: Failed to parse ROS arguments: Couldn't parse "
                                   "parameter override rule: '-p wait_for_subscriber:='"), done.stderr


def test_a_params_file_that_is_not_there_exits_2_with_one_line():
    done = run('clutch_thermal', 'thermal_node', '--ros-args', '--params-file', '/nonexistent.yaml')
    assert done.returncode == 2 and len(done.stderr.strip().splitlines()) == 1, done.stderr
    assert "Couldn't parse params file: '--params-file /nonexistent.yaml'" in done.stderr, done.stderr
    assert ', at /' not in done.stderr


def test_every_node_defaults_to_the_realtime_time_base():
    defaults = {}
    for package, name, config in NODES:
        parameters = yaml.safe_load(run(package, name, '--example-params').stdout)[name]['ros__parameters']
        defaults[name] = parameters.get('time_mode')
    assert defaults == {'dynamics_node': 'realtime', 'thermal_node': None,     # the same rule in both
                        'profile_player': 'realtime', 'recorder': None, 'foxglove_bridge': None}


@pytest.mark.ros
def test_an_integer_for_a_float_parameter_is_that_double(processes, tmp_path):
    """ROS users type integers: given for a float parameter with -p, in a --params-file or
    set at run time (ros2 param set: the SetParameters service), one is taken as the double,
    and the node reads and reports a double; the range and the type still hold."""
    params_file = tmp_path / 'thermal.yaml'
    params_file.write_text('thermal_node:\n  ros__parameters:\n    initial_temperature_C: 30\n')
    node = processes.start('clutch_thermal', 'thermal_node', '--ros-args',
                           '-p', 'ambient_temperature_C:=25', '--params-file', params_file)
    bench = TestNode('parameter_client')
    try:
        client = AsyncParameterClient(bench.node, 'thermal_node')
        assert client.wait_for_services(30.0), processes.output(node)

        def answer(future):
            assert bench.spin_until(future.done, 10.0), processes.output(node)
            return future.result()

        def typed(*names):
            return [(value.type, value.double_value)
                    for value in answer(client.get_parameters(list(names))).values]

        double = ParameterType.PARAMETER_DOUBLE
        assert typed('ambient_temperature_C', 'initial_temperature_C') == [(double, 25.0),
                                                                           (double, 30.0)]
        results = answer(client.set_parameters([Parameter('input_timeout_s', value=value)
                                                for value in (2, 0, 'soon')])).results
        assert results[0].successful, results[0].reason
        assert not results[1].successful and 'out of range' in results[1].reason
        assert not results[2].successful and 'type' in results[2].reason
        assert typed('input_timeout_s') == [(double, 2.0)]
        assert node.poll() is None, processes.output(node)
    finally:
        bench.close()


@pytest.mark.ros
@pytest.mark.parametrize('package, name, parameter', [
    ('clutch_dynamics', 'dynamics_node', 'publish_rate_hz:=-5'),
    ('clutch_thermal', 'thermal_node', 'period_s:=2')])
def test_an_integer_outside_a_float_parameters_range_exits_2_naming_the_range(package, name,
                                                                              parameter):
    done = run(package, name, '--ros-args', '-p', parameter)
    assert done.returncode == 2 and 'Traceback' not in done.stderr, done.stderr
    errors = [line for line in done.stderr.splitlines() if 'error' in line]
    assert len(errors) == 1 and 'out of range' in errors[0], done.stderr


def test_the_docs_parameter_reference_is_the_nodes_tables():
    import runpy
    from pathlib import Path
    docs = Path(__file__).resolve().parents[1] / 'docs'
    generated = runpy.run_path(str(docs / 'make_parameter_reference.py'))['reference']()
    assert (docs / 'parameters.md').read_text() == generated, (
        'docs/parameters.md differs from the nodes\' parameter tables; regenerate it: '
        'python docs/make_parameter_reference.py')
    for name in ('dynamics_node', 'thermal_node', 'profile_player', 'recorder', 'player',
                 'foxglove_bridge'):
        assert f'\n## {name}\n' in generated
