from collections import defaultdict
import os
import random
import resource

import pytest

# Domain ids above 101 map to UDP ports that clash with Linux's ephemeral range.
MAX_SAFE_DOMAIN_ID = 101
# `make test`'s workers (pytest-xdist) run modules side by side, each worker on its own
# domain this far from the last: clear of the domains tests derive from theirs (+1 to +41).
WORKER_DOMAIN_STEP = 50


def worker_domain(base: int, worker: str) -> int:
    """Return xdist worker `worker`'s domain ('gw0', 'gw1'; '' without workers) from `base`."""
    index = int(worker[2:]) if worker.startswith('gw') else 0
    if index == 0:
        return base
    return (base - 1 + WORKER_DOMAIN_STEP * index) % MAX_SAFE_DOMAIN_ID + 1


@pytest.fixture(scope='module')
def isolated_ros_domain():
    """
    Give a test module a ROS domain of its own, discovery limited to this machine.

    A ROS_DOMAIN_ID set by the caller (CI, a developer's shell) is the first worker's, and
    the others' are stepped from it; otherwise the run's is picked in 1..101 from the run's
    id (the same in every worker) or the process id.
    """
    saved = {k: os.environ.get(k) for k in ('ROS_DOMAIN_ID', 'ROS_AUTOMATIC_DISCOVERY_RANGE')}
    run = os.environ.get('PYTEST_XDIST_TESTRUNUID') or os.getpid()
    base = int(saved['ROS_DOMAIN_ID'] or random.Random(run).randint(1, MAX_SAFE_DOMAIN_ID))
    domain = worker_domain(base, os.environ.get('PYTEST_XDIST_WORKER', ''))
    os.environ['ROS_DOMAIN_ID'] = str(domain)
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    yield os.environ['ROS_DOMAIN_ID']
    for key, value in saved.items():
        if value is None:
            os.environ.pop(key, None)
        else:
            os.environ[key] = value


@pytest.fixture(scope='module')
def output_dir(tmp_path_factory):
    """Where a module's optimiser writes its logs and bags."""
    return tmp_path_factory.mktemp('output')


@pytest.fixture(scope='module')
def nodes(isolated_ros_domain, tmp_path_factory, output_dir, request):
    """
    Return the system's nodes for a test module, stopped after it (even on failure).

    A module may define `node_parameters(output_dir) -> {node: {parameter: value}}` and
    `STARTED_NODES` (a subset of the system table); the optimiser writes into output_dir.
    """
    from whip_tools.launcher import NodeProcesses, NODES
    parameters = {'whip_optimizer': {'output_dir': output_dir}}
    for name, values in getattr(request.module, 'node_parameters', lambda _: {})(
            output_dir).items():
        parameters.setdefault(name, {}).update(values)
    logs = tmp_path_factory.mktemp('node-logs')
    request.module.NODE_LOGS = logs             # a failing test's report names them
    with NodeProcesses(parameters, nodes=getattr(request.module, 'STARTED_NODES', NODES),
                       log_dir=logs) as processes:
        yield processes


@pytest.fixture(scope='module')
def client(nodes):
    """Return a node of the test process, spun in a background thread."""
    from whip_tools.ros_client import ros_node
    with ros_node('whip_test') as node:
        yield node


@pytest.fixture(scope='module')
def episodes(client):
    """Return episodes over the module's nodes, checked active and at their control period."""
    from whip_optimizer.node_episodes import NodeEpisodes
    episodes = NodeEpisodes(client, timeout_s=120.0)
    episodes.check_active()
    episodes.resolve_control_period()
    return episodes


# Files run first: the longest (make demo's full search, ~200-290 s), so that the other
# worker runs the rest beside it instead of idling at the end of `make test`'s parallel part.
FIRST = ('test_demo.py',)
# Files run last: the container test, whose image .ci/run builds in the background meanwhile.
LAST = ('test_docker.py',)


def pytest_collection_modifyitems(items):
    """Order the files: FIRST, then the others as collected, then LAST."""
    items.sort(key=lambda item: (item.path.name not in FIRST) + (item.path.name in LAST))


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    """
    Name where the nodes' logs are in the report of a failed test of a module with nodes.

    A teardown's report carries the test's CPU seconds (xdist sends it to the controller).
    """
    outcome = yield
    report = outcome.get_result()
    if call.when == 'teardown':
        report.user_properties.append(('cpu_s', _cpu_seconds() - item.cpu_at_start))
    logs = getattr(item.module, 'NODE_LOGS', None)
    if report.failed and logs is not None:
        tails = [f"the nodes' output, one log per node: {logs}"]
        for log in sorted(logs.glob('*.log')):          # their ends, for a CI run's output
            tails += [f'--- {log.name}, its last lines:',
                      *log.read_text(errors='replace').splitlines()[-12:]]
        report.sections.append(('node logs', '\n'.join(tails)))


# The files whose tests (and the processes they started and waited for) took the most CPU,
# with their wall time: on 2 cores the CPU is what the suite's length is made of, and a file
# whose wall time is well above its CPU time waits.
CPU_FILES_SHOWN = 15
_cpu_by_file = defaultdict(float)
_wall_by_file = defaultdict(float)


def _cpu_seconds() -> float:
    """CPU time of this process and of the children it has waited for, user and system."""
    used = 0.0
    for who in (resource.RUSAGE_SELF, resource.RUSAGE_CHILDREN):
        usage = resource.getrusage(who)
        used += usage.ru_utime + usage.ru_stime
    return used


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_protocol(item):
    item.cpu_at_start = _cpu_seconds()
    yield


def pytest_runtest_logreport(report):
    _wall_by_file[report.fspath] += report.duration
    for key, value in report.user_properties:
        if key == 'cpu_s':
            _cpu_by_file[report.fspath] += value


def pytest_terminal_summary(terminalreporter):
    if not _cpu_by_file:
        return
    total = sum(_cpu_by_file.values())
    terminalreporter.section(f'CPU seconds by file (tests and the processes they waited for; '
                             f'{total:.0f} s in all), and wall seconds')
    for path, used in sorted(_cpu_by_file.items(), key=lambda kv: -kv[1])[:CPU_FILES_SHOWN]:
        terminalreporter.write_line(f'{used:8.1f}s CPU {_wall_by_file[path]:8.1f}s wall  {path}')
