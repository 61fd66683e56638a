"""Plant, controller and optimiser nodes, each with its YAML (for full ROS 2 installs).

    ros2 launch whip_bringup whip.launch.py control_period:=0.001

The nodes come from config/system.yaml, the table `whip up` reads too. The managed
(lifecycle) nodes are configured when they start and activated once inactive, as `whip up`
does.
"""
from pathlib import Path

import lifecycle_msgs.msg
import yaml
from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, EmitEvent, RegisterEventHandler
from launch.events import matches_action
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import LifecycleNode, Node
from launch_ros.event_handlers import OnStateTransition
from launch_ros.events.lifecycle import ChangeState


def _transition(node, transition_id):
    return EmitEvent(event=ChangeState(lifecycle_node_matcher=matches_action(node),
                                       transition_id=transition_id))


def _managed(node):
    """Configure `node` at start, activate it once it is inactive."""
    return [
        node,
        RegisterEventHandler(OnStateTransition(
            target_lifecycle_node=node, goal_state='inactive',
            entities=[_transition(node, lifecycle_msgs.msg.Transition.TRANSITION_ACTIVATE)])),
        _transition(node, lifecycle_msgs.msg.Transition.TRANSITION_CONFIGURE),
    ]


def generate_launch_description():
    """One node action per entry of the system table."""
    config = Path(get_package_share_directory('whip_bringup')) / 'config'
    table = yaml.safe_load((config / 'system.yaml').read_text())['nodes']
    overrides = {'whip_plant': {'control_period': LaunchConfiguration('control_period')}}
    actions = [DeclareLaunchArgument('control_period', default_value='0.0001',
                                     description='plant control period (s), a multiple of '
                                     '0.1 ms')]
    for entry in table:
        parameters = [str(config / entry['parameters'])]
        if entry['name'] in overrides:
            parameters.append(overrides[entry['name']])
        options = dict(package=entry['package'], executable=entry['executable'],
                       name=entry['name'], parameters=parameters, output='screen')
        if entry['managed']:
            actions += _managed(LifecycleNode(namespace='', **options))
        else:
            actions.append(Node(**options))
    return LaunchDescription(actions)
