"""The URDF file is the generated description, and its ros2_control block is complete."""
from pathlib import Path
import xml.etree.ElementTree as ElementTree

from whip_common.study import JOINT_NAMES
from whip_description.urdf import build_urdf

URDF_FILE = Path(__file__).parents[1] / 'urdf' / 'whip_arm.urdf'


def test_the_installed_file_is_the_generated_description():
    assert URDF_FILE.read_text() == build_urdf()


def test_every_joint_has_an_effort_command_and_position_velocity_states():
    robot = ElementTree.fromstring(build_urdf())
    block = robot.find('ros2_control')
    assert block.find('hardware/plugin').text
    declared = {joint.get('name'): ([c.get('name') for c in joint.iter('command_interface')],
                                    [s.get('name') for s in joint.iter('state_interface')])
                for joint in block.iter('joint')}
    assert declared == {name: (['effort'], ['position', 'velocity']) for name in JOINT_NAMES}
    moving = [j.get('name') for j in robot.findall('joint') if j.get('type') != 'fixed']
    assert moving == list(JOINT_NAMES)
