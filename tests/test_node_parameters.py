"""One parameter table per node: --help lists it, --example-params prints the example params
file the package ships (so the shipped file cannot drift from the node), and the nodes'
defaults agree on the time base (16.2: realtime everywhere, no node assumes lockstep)."""
import subprocess

import pytest
import yaml

from conftest import executable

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


def test_every_node_defaults_to_the_realtime_time_base():
    defaults = {}
    for package, name, config in NODES:
        parameters = yaml.safe_load(run(package, name, '--example-params').stdout)[name]['ros__parameters']
        defaults[name] = parameters.get('time_mode')
    assert defaults == {'dynamics_node': 'realtime', 'thermal_node': None,     # the same rule in both
                        'profile_player': 'realtime', 'recorder': None, 'foxglove_bridge': None}
