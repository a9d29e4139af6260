"""Write docs/parameters.md, the parameter reference of every node, from the nodes' own
parameter tables (the tables behind --help and --example-params; a test keeps the file
equal to them).

    source scripts/env.sh && python docs/make_parameter_reference.py
"""
import importlib
from pathlib import Path

HERE = Path(__file__).resolve().parent
#: (executable, module holding its PARAMETERS) in the order of the reference
NODES = (('dynamics_node', 'clutch_dynamics.dynamics_node'),
         ('thermal_node', 'clutch_thermal.thermal_node'),
         ('profile_player', 'clutch_driver_input.profile_player'),
         ('recorder', 'clutch_bag.recorder'),
         ('player', 'clutch_bag.player'),
         ('foxglove_bridge', 'clutch_bag.foxglove_bridge'))
HEADER = '''# Parameter reference

Every parameter of every node, with its default, its range or choices, and whether
`ros2 param set` may change it while the node runs. Generated from the nodes' parameter
tables — the ones behind each node's `--help` and `--example-params` — by
`python docs/make_parameter_reference.py`; a test keeps this file equal to them. Give them
with `--ros-args -p name:=value` or `--params-file FILE`; a float parameter takes an
integer as that double. "from parameters_file": the default is the value of the physics
parameter file the node loads (the shipped `gkinis2019_parameters.yaml` by default).
'''


def reference():
    """The text of docs/parameters.md."""
    sections = [HEADER]
    for name, module in NODES:
        table = importlib.import_module(module).PARAMETERS
        sections.append(f'## {name}\n\n{table.markdown()}')
    return '\n'.join(sections)


def main():
    (HERE / 'parameters.md').write_text(reference())


if __name__ == '__main__':
    main()
