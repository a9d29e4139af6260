"""composed_suite: the suite's nodes in one process, on one executor.

    composed_suite [--nodes recorder,thermal_node,profile_player,dynamics_node] \\
        --ros-args --params-file PARAMS.yaml

The rclpy counterpart of an rclcpp component container: the same node classes as the
separate executables (dynamics_node, thermal_node, profile_player, recorder, and the
foxglove_bridge when named), with their
names, parameters (one params file, a section per node) and topics, so `ros2 topic echo`,
a controller in another process and the bag see exactly the graph of the separate-process
suite. What changes is the cost of a message: a delivery between two nodes of one process
does not wake another process (Fast DDS delivers within the participant), and one executor
serves every callback. Exit codes and signals are those of every node (clutch_common.
node_main): Ctrl-C finalizes the bag; a node that raises ends the process with exit 1 and
its name on stderr; the process ends when the dynamics node reaches duration_s.
"""
import argparse
import sys

from clutch_bag.foxglove_bridge import FoxgloveBridge
from clutch_bag.recorder import Recorder
from clutch_common.node_main import non_ros_args, run_nodes
from clutch_common.start_gate import node_names
from clutch_driver_input.profile_player import ProfilePlayer
from clutch_dynamics.dynamics_node import DynamicsNode
from clutch_thermal.thermal_node import ThermalNode

#: the nodes a composed suite can hold, in the order they are created (the dynamics node
#: last, like run_suite starts it: its peers exist when it looks for them)
NODE_CLASSES = {cls.NODE_NAME: cls for cls in (Recorder, FoxgloveBridge, ThermalNode, ProfilePlayer,
                                                DynamicsNode)}
#: without --nodes: the suite (the Foxglove bridge only when asked for)
DEFAULT_NODES = ','.join(name for name in NODE_CLASSES if name != FoxgloveBridge.NODE_NAME)


def node_classes(names):
    """The node classes of a comma-separated list of node names (ValueError if unknown)."""
    wanted = node_names(names)
    unknown = [name for name in wanted if name not in NODE_CLASSES]
    if unknown or not wanted:
        raise ValueError(f"unknown node(s) {', '.join(unknown) or '(none given)'}; "
                         f"known: {', '.join(NODE_CLASSES)}")
    return [cls for name, cls in NODE_CLASSES.items() if name in wanted]


def main(args=None):
    argv = list(sys.argv if args is None else args)
    parser = argparse.ArgumentParser(prog='composed_suite', add_help=False)
    parser.add_argument('--nodes', default=DEFAULT_NODES)
    known, rest = parser.parse_known_args(non_ros_args(argv, 'composed_suite')[1:])
    try:
        classes = node_classes(known.nodes)
    except ValueError as error:
        print(f'composed_suite: error: --nodes: {error}', file=sys.stderr)
        return 2
    passed = [argv[0]] + rest + (argv[argv.index('--ros-args'):] if '--ros-args' in argv else [])
    return run_nodes(classes, passed, prog='composed_suite', description=__doc__,
                     epilog=f"--nodes NAMES  comma-separated subset of {', '.join(NODE_CLASSES)} "
                            f'(default: {DEFAULT_NODES})')


if __name__ == '__main__':
    sys.exit(main())
