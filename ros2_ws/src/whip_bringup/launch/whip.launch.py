"""Plant, controller and optimiser nodes, each with its YAML (for full ROS 2 installs).

    ros2 launch whip_bringup whip.launch.py control_period:=0.001

The nodes come from config/system.yaml, the table `whip up` reads too.
"""
from pathlib import Path

import yaml
from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node


def generate_launch_description():
    """One Node action per entry of the system table."""
    config = Path(get_package_share_directory('whip_bringup')) / 'config'
    table = yaml.safe_load((config / 'system.yaml').read_text())['nodes']
    overrides = {'whip_plant': {'control_period': LaunchConfiguration('control_period')}}
    nodes = [Node(package=entry['package'], executable=entry['executable'], name=entry['name'],
                  parameters=[str(config / entry['parameters']),
                              *([overrides[entry['name']]] if entry['name'] in overrides else [])])
             for entry in table]
    return LaunchDescription([
        DeclareLaunchArgument('control_period', default_value='0.0001',
                              description='plant control period (s), a multiple of 0.1 ms'),
        *nodes,
    ])
