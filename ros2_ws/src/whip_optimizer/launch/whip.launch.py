"""Plant, controller and optimiser nodes, each with its YAML (for full ROS 2 installs).

    ros2 launch whip_optimizer whip.launch.py control_period:=0.001
On the pip-based setup, `whip up` does the same.
"""
import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node


def _config(package, node):
    return os.path.join(get_package_share_directory(package), 'config', f'{node}.yaml')


def generate_launch_description():
    control_period = LaunchConfiguration('control_period')
    return LaunchDescription([
        DeclareLaunchArgument('control_period', default_value='0.0001',
                              description='plant control period (s), a multiple of 0.1 ms'),
        Node(package='whip_sim', executable='plant_node', name='whip_plant',
             parameters=[_config('whip_sim', 'whip_plant'), {'control_period': control_period}]),
        Node(package='whip_controller', executable='impedance_controller',
             name='impedance_controller',
             parameters=[_config('whip_controller', 'impedance_controller')]),
        Node(package='whip_optimizer', executable='optimiser_node', name='whip_optimizer',
             parameters=[_config('whip_optimizer', 'whip_optimizer')]),
    ])
