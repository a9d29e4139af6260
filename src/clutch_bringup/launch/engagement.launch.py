"""The whole suite of one scenario on a ROS 2 Jazzy install.

    ros2 launch clutch_bringup engagement.launch.py                       # engagement_new
    ros2 launch clutch_bringup engagement.launch.py lining:=worn
    ros2 launch clutch_bringup engagement.launch.py scenario:=/path/my_scenario.yaml
    ros2 launch clutch_bringup engagement.launch.py time_mode:=realtime composed:=true
    ros2 launch clutch_bringup engagement.launch.py namespace:=/rig1      # a second rig
    ros2 launch clutch_bringup engagement.launch.py profile:=bags/run1    # replay a log

Reads the scenario with clutch_bringup.scenario and gives every node exactly the
parameters, namespace and remappings run_suite gives it (scenario.node_parameters,
scenario.ros_arguments), and names the bag by run_suite's rule (suite.run_names: the
scenario and the value of every override, engagement_new-worn-realtime-<stamp> for
lining:=worn time_mode:=realtime). All nodes start at once, as run_suite starts them: the
dynamics node holds t = 0 until the recorder and the thermal node have
subscribed (wait_for_subscribers), the profile player until the dynamics node has, so the
bag is complete whatever the start order. composed:=true runs them in one composed_suite
process. The launch ends when the dynamics node (or the composed process) exits at
duration_s.
"""
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, EmitEvent, OpaqueFunction, RegisterEventHandler
from launch.event_handlers import OnProcessExit
from launch.events import Shutdown
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

from clutch_bringup import scenario as scn
from clutch_bringup.suite import run_names, write_run_files

OVERRIDES = ('lining', 'time_mode', 'controller', 'profile', 'namespace')


def nodes_for(context):
    overrides = {key: LaunchConfiguration(key).perform(context) or None for key in OVERRIDES}
    for key in ('composed', 'foxglove'):           # true | false | '' (the scenario's)
        value = LaunchConfiguration(key).perform(context)
        overrides[key] = {'true': True, 'false': False}.get(value.lower()) if value else None
    s = scn.load_scenario(LaunchConfiguration('scenario').perform(context), **overrides)
    # run_suite's naming rule (suite.run_names): <scenario>-<override values>-<stamp>
    bag_dir, run_dir = run_names(s, LaunchConfiguration('name').perform(context) or None)
    params_file = str(write_run_files(s, bag_dir, run_dir))     # node-name keyed, as run_suite
    nodes = scn.node_parameters(s, bag_dir)
    common = dict(namespace=s.namespace or None, parameters=[params_file], output='screen',
                  remappings=[('/clock', 'clock')] if s.namespace else [])
    if s.composed:
        # no name=: a __node remap would rename every node of the process
        ends = Node(package='clutch_bringup', executable='composed_suite',
                    arguments=['--nodes', ','.join(node for (_, _, node) in nodes)], **common)
        actions = [ends]
    else:
        actions = []
        for package, executable, node_name in nodes:
            actions.append(Node(package=package, executable=executable, name=node_name, **common))
            if executable == 'dynamics_node':
                ends = actions[-1]
    actions.append(RegisterEventHandler(OnProcessExit(
        target_action=ends, on_exit=[EmitEvent(event=Shutdown(reason='the run has ended'))])))
    return actions


def generate_launch_description():
    return LaunchDescription([
        DeclareLaunchArgument('scenario', default_value='engagement_new',
                              description='scenario file or shipped name (share/clutch_bringup/config)'),
        DeclareLaunchArgument('lining', default_value='', description='override: new | worn | state:0.3 | CSV'),
        DeclareLaunchArgument('time_mode', default_value='', description='override: lockstep | realtime'),
        DeclareLaunchArgument('controller', default_value='',
                              description='override: profile_player | external'),
        DeclareLaunchArgument('profile', default_value='',
                              description='override: a shipped profile, a profile file or a recorded bag'),
        DeclareLaunchArgument('namespace', default_value='', description='the rig namespace, e.g. /rig1'),
        DeclareLaunchArgument('composed', default_value='',
                              description='override: true (one process) | false (a process per node)'),
        DeclareLaunchArgument('foxglove', default_value='',
                              description="override: true (also serve Foxglove, on the scenario's "
                                          'foxglove_port, 8765 by default) | false'),
        DeclareLaunchArgument('name', default_value='', description='bag directory name'),
        OpaqueFunction(function=nodes_for),
    ])
