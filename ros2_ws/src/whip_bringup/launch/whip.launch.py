"""
Plant, controller and optimiser nodes, each with its YAML (for full ROS 2 installs).

    ros2 launch whip_bringup whip.launch.py control_period:=0.001 respawn:=true mocap:=true

The nodes come from config/system.yaml, the table `whip up` reads too. The managed
(lifecycle) nodes are configured whenever their process starts (a respawn too) and
activated once inactive, as `whip up` does. With respawn:=true a node that dies is started
again (launch_ros's respawn) and the optimiser waits for it (its restart_timeout) instead of
ending its search. robot_state_publisher publishes the arm's TF from joint_states and the
URDF of whip_description, for RViz and Foxglove. With mocap:=true the motion capture
stand-in (whip_mocap, an optional entry of the table) starts too, and the plant publishes
whip_state at the rate it samples, at its camera's instants (as `whip up --mocap` does).
"""
from pathlib import Path

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, EmitEvent, RegisterEventHandler
from launch.conditions import IfCondition
from launch.event_handlers import OnProcessStart
from launch.events import matches_action
from launch.substitutions import LaunchConfiguration, PythonExpression
from launch_ros.actions import LifecycleNode, Node
from launch_ros.event_handlers import OnStateTransition
from launch_ros.events.lifecycle import ChangeState
import lifecycle_msgs.msg
from whip_common.study import VIEWING_RATE
from whip_mocap.capture import DEFAULT_RATE, FEED_RATE
import yaml


def _transition(node, transition_id):
    return EmitEvent(event=ChangeState(lifecycle_node_matcher=matches_action(node),
                                       transition_id=transition_id))


def _managed(node):
    """Configure `node` whenever its process starts, activate it once it is inactive."""
    return [
        node,
        RegisterEventHandler(OnStateTransition(
            target_lifecycle_node=node, goal_state='inactive',
            entities=[_transition(node, lifecycle_msgs.msg.Transition.TRANSITION_ACTIVATE)])),
        RegisterEventHandler(OnProcessStart(
            target_action=node,
            on_start=[_transition(node, lifecycle_msgs.msg.Transition.TRANSITION_CONFIGURE)])),
    ]


def generate_launch_description():
    """One node action per entry of the system table."""
    config = Path(get_package_share_directory('whip_bringup')) / 'config'
    system = yaml.safe_load((config / 'system.yaml').read_text())
    respawn = LaunchConfiguration('respawn')
    mocap = LaunchConfiguration('mocap')
    overrides = {'whip_plant': {'control_period': LaunchConfiguration('control_period'),
                                'viewing_rate': PythonExpression(
                                    [f"{FEED_RATE} if '", mocap,
                                     f"' == 'true' else {VIEWING_RATE}"]),
                                'camera_rate': PythonExpression(
                                    [f"{DEFAULT_RATE} if '", mocap, "' == 'true' else 0.0"])},
                 'whip_optimizer': {'restart_timeout': PythonExpression(
                     [f"{system['respawn']['restart_timeout']} if '", respawn,
                      "' == 'true' else 0.0"])}}
    actions = [DeclareLaunchArgument('control_period', default_value='0.0001',
                                     description='plant control period (s), a multiple of '
                                     '0.1 ms'),
               DeclareLaunchArgument('respawn', default_value='false',
                                     description='restart a node that dies (true/false)'),
               DeclareLaunchArgument('mocap', default_value='false',
                                     description='start the motion capture stand-in too '
                                     '(true/false)')]
    for entry in system['nodes']:
        parameters = [str(config / entry['parameters'])]
        if entry['name'] in overrides:
            parameters.append(overrides[entry['name']])
        options = {'package': entry['package'], 'executable': entry['executable'],
                   'name': entry['name'], 'parameters': parameters, 'output': 'screen',
                   'respawn': respawn, 'respawn_delay': system['respawn']['delay']}
        if entry.get('optional'):
            options['condition'] = IfCondition(mocap)
        if entry.get('nice'):
            options['prefix'] = f"nice -n {entry['nice']}"
        if entry['managed']:
            actions += _managed(LifecycleNode(namespace='', **options))
        else:
            actions.append(Node(**options))
    urdf = Path(get_package_share_directory('whip_description')) / 'urdf' / 'whip_arm.urdf'
    actions.append(Node(package='robot_state_publisher', executable='robot_state_publisher',
                        parameters=[{'robot_description': urdf.read_text()}], output='screen'))
    return LaunchDescription(actions)
