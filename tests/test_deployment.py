"""The full-ROS path, checked as far as this machine allows (no ros2cli, launch, Docker)."""
import ast
from pathlib import Path
import re
import shlex
import shutil
import subprocess

from ament_index_python.packages import get_package_prefix, get_package_share_directory
from catkin_pkg.package import parse_package
import pytest
import readme
import yaml

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / 'ros2_ws' / 'src'
PACKAGES = sorted(p.parent.name for p in SRC.glob('*/package.xml'))
KEYS = yaml.safe_load((ROOT / 'docker' / 'rosdep-keys.yaml').read_text())
# What the optimiser node serves (checked against its code below).
SERVICES = {'/optimise': 'whip_msgs/srv/Optimise'}
ACTIONS = {'/optimise': 'whip_msgs/action/Optimise', '/campaign': 'whip_msgs/action/Campaign'}
# Topics the system's nodes publish (whip_sim's transport, the controller, the optimiser).
TOPICS = {'/joint_states', '/torque_command', '/effort_controller/commands', '/clock',
          '/whip_state', '/whip_markers', '/robot_description', '/diagnostics',
          '/optimise/progress'}
IMAGE_ROOT = '/opt/whip/'          # where docker/Dockerfile puts the repository's files


def test_dockerfile_passes_hadolint():
    run = subprocess.run([shutil.which('hadolint'), str(ROOT / 'docker' / 'Dockerfile')],
                         capture_output=True, text=True, timeout=60)
    assert run.returncode == 0, run.stdout + run.stderr


def test_dockerfiles_install_the_pinned_dependencies():
    dockerfile = (ROOT / 'docker' / 'Dockerfile').read_text()
    assert 'COPY requirements.txt' in dockerfile and 'bash scripts/setup_venv.sh' in dockerfile
    ros = (ROOT / 'docker' / 'Dockerfile.ros').read_text()     # rosdep, then pip for the rest
    (pattern,) = re.findall(r"grep -E '\^\(([^)]*)\)=='", ros)
    assert set(pattern.split('|')) == set(KEYS['pip'])


@pytest.mark.parametrize('name', PACKAGES)
def test_package_xml_is_valid_format_3(name):
    package = parse_package(str(SRC / name / 'package.xml'))
    package.validate()
    assert package.package_format == 3 and package.name == name


@pytest.mark.parametrize('name', PACKAGES)
def test_every_rosdep_key_is_known_for_noble(name):
    package = parse_package(str(SRC / name / 'package.xml'))
    known = set(KEYS['python']) | set(KEYS['ros']) | set(PACKAGES)
    keys = {d.name for d in package.build_depends + package.exec_depends + package.test_depends
            + package.buildtool_depends + package.build_export_depends}
    assert keys <= known, keys - known


def console_scripts(name):
    if not (SRC / name / 'setup.py').exists():         # ament_cmake: no executables
        return []
    setup = ast.parse((SRC / name / 'setup.py').read_text())
    scripts = []
    for node in ast.walk(setup):
        if isinstance(node, ast.Constant) and isinstance(node.value, str) and \
                re.fullmatch(r'\w+ = [\w.]+:\w+', node.value):
            scripts.append(node.value.split(' = ')[0])
    return scripts


@pytest.mark.parametrize('name', PACKAGES)
def test_install_layout_is_what_ros2_run_expects(name):
    prefix = Path(get_package_prefix(name))
    assert (prefix / 'share' / 'ament_index' / 'resource_index' / 'packages' / name).exists()
    assert (prefix / 'share' / name / 'package.xml').exists()
    for script in console_scripts(name):
        assert (prefix / 'lib' / name / script).is_file(), f'{name}/{script}'


def test_launch_file_parses_and_names_what_exists():
    launch = Path(get_package_share_directory('whip_bringup')) / 'launch' / 'whip.launch.py'
    tree = ast.parse(launch.read_text())             # `launch` itself is not installable here
    assert any(isinstance(n, ast.FunctionDef) and n.name == 'generate_launch_description'
               for n in tree.body)
    config = Path(get_package_share_directory('whip_bringup')) / 'config'
    for entry in yaml.safe_load((config / 'system.yaml').read_text())['nodes']:
        prefix = Path(get_package_prefix(entry['package']))
        assert (prefix / 'lib' / entry['package'] / entry['executable']).is_file(), entry
        assert (config / entry['parameters']).is_file(), entry


def readme_commands():
    """
    README's full-ROS-install block, each line read and checked against the workspace.

    ros2cli, rosdep and colcon are missing from the PyPI install, so these lines are checked
    here rather than run; the container lines are run by test_docker.
    """
    return [shlex.split(line) for line in readme.block('full ROS install')]


def interface_fields(kind: str, type_name: str, part: int = 0) -> set:
    package, _, name = type_name.split('/')
    path = Path(get_package_share_directory(package)) / kind / f'{name}.{kind}'
    assert path.exists(), type_name
    text = path.read_text().split('\n---\n')[part]
    return {line.split()[1] for line in text.splitlines()
            if line.strip() and not line.lstrip().startswith('#')}


def node_parameters(node: str) -> set:
    config = Path(get_package_share_directory('whip_bringup')) / 'config'
    for entry in yaml.safe_load((config / 'system.yaml').read_text())['nodes']:
        if f'/{entry["name"]}' == node:
            (body,) = yaml.safe_load((config / entry['parameters']).read_text()).values()
            return set(body['ros__parameters']), entry['managed']
    raise AssertionError(f'no node {node} in the system table')


def check_ros2(words):
    verb, rest = words[1], words[2:]
    if verb == 'run':
        package, executable = rest[:2]
        assert (Path(get_package_prefix(package)) / 'lib' / package / executable).is_file()
        for i, word in enumerate(rest):
            if word == '--params-file':
                file = rest[i + 1].replace(IMAGE_ROOT, str(ROOT) + '/')   # a path in the image
                assert (ROOT / 'ros2_ws' / file).exists() or Path(file).exists(), file
    elif verb == 'launch':
        package, launch_file = rest[:2]
        assert (Path(get_package_share_directory(package)) / 'launch' / launch_file).exists()
        for argument in rest[2:]:
            name = argument.split(':=')[0]
            launch = Path(get_package_share_directory(package)) / 'launch' / launch_file
            assert f"DeclareLaunchArgument('{name}'" in launch.read_text(), name
    elif verb == 'service':
        name, type_name, values = rest[1], rest[2], yaml.safe_load(rest[3])
        assert SERVICES[name] == type_name
        assert set(values) <= interface_fields('srv', type_name), values
    elif verb == 'action':
        options = [w for w in rest[1:] if not w.startswith('--')]
        name, type_name, values = options[0], options[1], yaml.safe_load(options[2])
        assert ACTIONS[name] == type_name
        assert set(values) <= interface_fields('action', type_name), values
    elif verb == 'lifecycle':
        _, managed = node_parameters(rest[1])
        assert managed, rest[1]
        if rest[0] == 'set':
            assert rest[2] in ('configure', 'activate', 'deactivate', 'cleanup', 'shutdown')
    elif verb == 'param':
        names, _ = node_parameters(rest[1])
        assert rest[2] in names, rest[2]
    elif verb == 'bag':
        assert rest[0] in ('info', 'play', 'record')
    elif verb == 'topic':
        assert rest[0] in ('echo', 'hz', 'info') and rest[1] in TOPICS, rest
    else:
        raise AssertionError(f'unchecked ros2 verb {verb}')


def test_readme_commands_name_what_the_workspace_has():
    commands = readme_commands()
    ros2 = [c for c in commands if c[0] == 'ros2']
    verbs = {c[1] for c in ros2}
    assert {'run', 'launch', 'service', 'action', 'param', 'lifecycle', 'bag'} <= verbs
    for words in ros2:
        check_ros2(words)
    rosdep = next(c for c in commands if c[0] == 'rosdep')
    assert Path(ROOT, rosdep[rosdep.index('--from-paths') + 1]).is_dir()


def test_the_optimiser_serves_the_names_the_readme_uses():
    code = (SRC / 'whip_optimizer' / 'whip_optimizer' / 'optimise_server.py').read_text()
    assert "create_service(Optimise, 'optimise'" in code
    assert "GoalServer(node, OptimiseAction, 'optimise'" in code
    compose = yaml.safe_load((ROOT / 'docker' / 'compose.yaml').read_text())
    for service in ('plant', 'controller', 'optimiser'):
        check_whip_up(compose['services'][service]['command'])


def check_whip_up(words):
    """`whip up --nodes NODE [-p NODE:NAME:=VALUE]`: a node of the table, its parameters."""
    assert words[:3] == ['whip', 'up', '--nodes'], words
    node = words[3]
    names, _ = node_parameters(f'/{node}')
    for i, word in enumerate(words):
        if word == '-p':
            owner, assignment = words[i + 1].split(':', 1)
            assert owner == node and assignment.split(':=')[0] in names, words[i + 1]
