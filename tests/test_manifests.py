"""Every package.xml declares what its code imports, and the packages form a stack."""
import ast
from pathlib import Path
import sys

from ament_index_python.packages import get_packages_with_prefixes
from catkin_pkg.package import parse_package
import pytest

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / 'ros2_ws' / 'src'
# Third-party Python libraries that have rosdep keys.
ROSDEP_KEYS = {'numpy': 'python3-numpy', 'matplotlib': 'python3-matplotlib',
               'yaml': 'python3-yaml', 'pytest': 'python3-pytest'}
# ROS packages the launch files import that have no wheel here (full ROS installs have them).
ROS_ONLY_ON_FULL_INSTALLS = {'launch', 'launch_ros'}
# Import names that differ from their pip distribution's name.
PIP_DISTRIBUTION = {'foxglove': 'foxglove-sdk', 'imageio_ffmpeg': 'imageio-ffmpeg'}
# Each package may depend only on packages of lower layers: no sideways or upward edge.
LAYERS = [('whip_msgs',), ('whip_common',), ('whip_description',),
          ('whip_sim', 'whip_controller', 'whip_bag', 'whip_mocap'), ('whip_search',),
          ('whip_strike',),
          ('whip_optimizer',), ('whip_analysis',), ('whip_bringup',), ('whip_tools',)]
LAYER = {name: level for level, names in enumerate(LAYERS) for name in names}
PACKAGES = sorted(p.parent.name for p in SRC.glob('*/package.xml'))


def manifest(name):
    return parse_package(str(SRC / name / 'package.xml'))


def declared(package, tests: bool = False) -> set:
    """Return what a package declares for its code (`tests`: for its test/ folder too)."""
    names = {d.name for d in package.build_depends + package.exec_depends
             + package.build_export_depends + package.buildtool_depends}
    return names | {d.name for d in package.test_depends} if tests else names


def pip_requirements(package) -> set:
    return {e.content.strip() for e in package.exports if e.tagname == 'pip_requirement'}


def imported_modules(name, tests: bool = False) -> dict:
    """
    Top-level module -> the first file importing it, over the package's code.

    `tests`: over its test/ folder (what `colcon test` runs) instead.
    """
    found = {}
    files = [p for p in (SRC / name).rglob('*.py') if p.name != 'setup.py'
             and (p.relative_to(SRC / name).parts[0] == 'test') == tests]
    for path in files:
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.Import):
                modules = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0:
                modules = [node.module]
            else:
                continue
            for module in modules:
                found.setdefault(module.split('.')[0], path.relative_to(SRC))
    return found


def ros_packages() -> set:
    return set(get_packages_with_prefixes()) | ROS_ONLY_ON_FULL_INSTALLS | set(PACKAGES)


def pinned_requirements() -> set:
    lines = (ROOT / 'requirements.txt').read_text().splitlines()
    return {line.split('==')[0].split('[')[0].strip().lower() for line in lines
            if line.strip() and not line.startswith('#')}


def test_the_layout_has_every_package():
    assert set(PACKAGES) == set(LAYER)


@pytest.mark.parametrize('tests', [False, True], ids=['code', 'tests'])
@pytest.mark.parametrize('name', PACKAGES)
def test_every_import_is_declared(name, tests):
    package = manifest(name)
    deps, pip, ros = declared(package, tests), pip_requirements(package), ros_packages()
    problems = []
    for module, where in sorted(imported_modules(name, tests).items()):
        if module in sys.stdlib_module_names or module == name:
            continue
        if module in ros:
            if module not in deps:
                problems.append(f'{where}: ROS package {module} is not a depend/exec_depend')
        elif module in ROSDEP_KEYS:
            if ROSDEP_KEYS[module] not in deps:
                problems.append(f'{where}: {module} needs <exec_depend>{ROSDEP_KEYS[module]}')
        elif PIP_DISTRIBUTION.get(module, module) not in pip:
            problems.append(f'{where}: {module} is neither a rosdep key nor a pip_requirement')
    assert not problems, '\n'.join(problems)


@pytest.mark.parametrize('name', PACKAGES)
def test_pip_requirements_are_pinned_in_requirements_txt(name):
    missing = pip_requirements(manifest(name)) - pinned_requirements()
    assert not missing, f'{name} names pip packages requirements.txt does not pin: {missing}'


@pytest.mark.parametrize('name', PACKAGES)
def test_dependencies_point_down_the_stack(name):
    ours = {d for d in declared(manifest(name), tests=True) if d in LAYER}
    upward = {d for d in ours if LAYER[d] >= LAYER[name]}
    assert not upward, f'{name} (layer {LAYER[name]}) depends on {upward}'


def test_plant_and_controller_do_not_know_each_other_or_the_optimiser():
    assert not {'whip_controller', 'whip_optimizer'} & set(imported_modules('whip_sim'))
    assert not {'whip_sim', 'whip_optimizer'} & set(imported_modules('whip_controller'))


def test_the_optimiser_imports_no_analysis_or_plots_and_the_analysis_no_ros():
    assert not {'whip_analysis', 'matplotlib'} & set(imported_modules('whip_optimizer'))
    assert 'rclpy' not in imported_modules('whip_analysis')
    # whip_common stands on the interfaces alone (whip_msgs, the layer below it)
    assert not [m for m in imported_modules('whip_common') if m.startswith('whip_')
                and m not in ('whip_common', 'whip_msgs')]


def architecture_rows() -> dict:
    """Return {package: the cells of its row} of docs/architecture.md's package table."""
    import re
    rows = {}
    for line in (ROOT / 'docs' / 'architecture.md').read_text().splitlines():
        cells = [c.strip() for c in re.split(r'(?<!\\)\|', line.strip().strip('|'))]
        if len(cells) == 4 and cells[0].startswith('`whip_'):
            rows[cells[0].strip('`')] = cells
    return rows


def test_docs_architecture_names_every_module_of_every_package_and_no_other():
    import re
    rows = architecture_rows()
    assert set(rows) == set(PACKAGES), set(rows) ^ set(PACKAGES)
    for name in PACKAGES:
        if not (SRC / name / name).is_dir():
            continue
        modules = {p.name for p in (SRC / name / name).glob('*.py') if p.name != '__init__.py'}
        folders = {f'{p.name}/' for p in (SRC / name / name).iterdir()
                   if p.is_dir() and (p / '__init__.py').exists()}
        named = set(re.findall(r'`([a-z_]+\.py|[a-z_]+/)`', rows[name][2]))
        assert named == modules | folders, (name, sorted(named ^ (modules | folders)))
