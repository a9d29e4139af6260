"""The whole suite of one scenario on a ROS 2 Jazzy install.

    ros2 launch clutch_bringup engagement.launch.py                       # engagement_new
    ros2 launch clutch_bringup engagement.launch.py lining:=worn
    ros2 launch clutch_bringup engagement.launch.py scenario:=/path/my_scenario.yaml

Reads the scenario with clutch_bringup.scenario and gives every node exactly the
parameters run_suite gives it (scenario.node_parameters). Differences from run_suite:
all nodes start at once (lockstep: the recorder may miss the first messages if it
discovers the topics after the dynamics node has started; run_suite orders the start),
and the profile player starts playing by itself. The launch ends when the dynamics node
exits at duration_s.
"""
from datetime import datetime

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, EmitEvent, OpaqueFunction, RegisterEventHandler
from launch.event_handlers import OnProcessExit
from launch.events import Shutdown
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

from clutch_bringup import scenario as scn


def nodes_for(context):
    overrides = {key: LaunchConfiguration(key).perform(context) or None
                 for key in ('lining', 'time_mode', 'controller')}
    s = scn.load_scenario(LaunchConfiguration('scenario').perform(context), **overrides)
    name = LaunchConfiguration('name').perform(context) or \
        f"{s.name}-{datetime.now().strftime('%Y%m%d-%H%M%S')}"
    actions, dynamics = [], None
    for (package, executable, node_name), parameters in scn.node_parameters(
            s, s.output_dir / name).items():
        node = Node(package=package, executable=executable, name=node_name,
                    parameters=[parameters], output='screen')
        dynamics = node if executable == 'dynamics_node' else dynamics
        actions.append(node)
    actions.append(RegisterEventHandler(OnProcessExit(
        target_action=dynamics, on_exit=[EmitEvent(event=Shutdown(reason='dynamics_node finished'))])))
    return actions


def generate_launch_description():
    return LaunchDescription([
        DeclareLaunchArgument('scenario', default_value='engagement_new',
                              description='scenario file or shipped name (share/clutch_bringup/config)'),
        DeclareLaunchArgument('lining', default_value='', description='override: new | worn'),
        DeclareLaunchArgument('time_mode', default_value='', description='override: lockstep | realtime'),
        DeclareLaunchArgument('controller', default_value='',
                              description='override: profile_player | external'),
        DeclareLaunchArgument('name', default_value='', description='bag directory name'),
        OpaqueFunction(function=nodes_for),
    ])
