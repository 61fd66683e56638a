"""
Each node's YAML in whip_bringup is written from its schema and holds its declared defaults.

The defaults live in each node's table of Specs (whip_common.parameters); the YAML files are
written from them by `python -m whip_tools.interfaces_doc --write`. A YAML edited by hand, a
value that drifts from what the node declares, a parameter missing from the YAML or a key
the node does not declare fails here.
"""
from pathlib import Path

from ament_index_python.packages import get_package_share_directory
import pytest
import rclpy
from whip_bag.recorder_node import RecorderNode  # noqa: F401  (imported: it must load)
from whip_controller.controller_node import ImpedanceControllerNode
from whip_mocap.mocap_node import MocapNode
from whip_optimizer.optimiser_node import OptimiserNode
from whip_sim.plant_node import PlantNode
import yaml

CONFIG = Path(get_package_share_directory('whip_bringup')) / 'config'
ROOT = Path(__file__).resolve().parents[1]
# Parameters rclpy gives every node, and ones whose default depends on the machine (a path).
NOT_IN_YAML = {'use_sim_time', 'start_type_description_service', 'output_dir'}
NODES = {'whip_plant.yaml': PlantNode, 'impedance_controller.yaml': ImpedanceControllerNode,
         'whip_optimizer.yaml': OptimiserNode, 'whip_mocap.yaml': MocapNode}


@pytest.fixture(scope='module')
def context(isolated_ros_domain):
    context = rclpy.Context()
    rclpy.init(context=context)
    yield context
    rclpy.shutdown(context=context)


def yaml_parameters(path: Path) -> dict:
    (entry,) = yaml.safe_load(path.read_text()).values()      # one node per file
    return entry['ros__parameters']


@pytest.mark.parametrize('file_name', sorted(NODES))
def test_yaml_equals_the_declared_defaults(context, file_name):
    # A namespace of its own: these in-process nodes must never answer for the system's.
    node = NODES[file_name](context=context, namespace='/yaml_check')
    try:
        declared = {name: node.get_parameter(name).value
                    for name in node.list_parameters([], 0).names if name not in NOT_IN_YAML}
    finally:
        node.destroy_node()
    in_yaml = yaml_parameters(CONFIG / file_name)
    assert set(in_yaml) == set(declared)
    for name, value in in_yaml.items():
        expected = declared[name]
        assert type(value) is type(expected) and value == expected, (name, value, expected)


@pytest.mark.parametrize('file_name', sorted(NODES))
def test_yaml_is_what_the_schema_writes(file_name):
    from whip_tools.interfaces_doc import config_files
    source = ROOT / 'ros2_ws' / 'src' / 'whip_bringup' / 'config' / file_name
    assert source.read_text() == config_files()[file_name], \
        f'{file_name}: edited by hand? run python -m whip_tools.interfaces_doc --write'


def test_system_table_names_existing_parameter_files():
    table = yaml.safe_load((CONFIG / 'system.yaml').read_text())['nodes']
    assert {entry['parameters'] for entry in table} == set(NODES)
