"""Several plant and controller pairs in their own namespaces, episodes spread over them."""
import json
from pathlib import Path
import time

from helpers import local_search
import pytest
from whip_common.movement import Movement
from whip_common.study import TABLE1
from whip_common.targets import target_position
from whip_msgs.srv import Optimise
from whip_optimizer.node_episodes import NodeEpisodePool
from whip_search.episode import EpisodeRunner
from whip_search.target_search import SearchSpec
from whip_tools.launcher import LOCKSTEP_PAIR, NodeProcesses, NODES
from whip_tools.ros_client import optimise, ros_node

NAMESPACES = ('/worker0', '/worker1')


OPTIMISER = tuple(node for node in NODES if node.name == 'whip_optimizer')


@pytest.fixture(scope='module')
def output_dir(tmp_path_factory):
    return tmp_path_factory.mktemp('optimiser-output')


@pytest.fixture(scope='module')
def pairs(isolated_ros_domain, tmp_path_factory, output_dir):
    logs = tmp_path_factory.mktemp('worker-logs')
    started = []
    try:
        for ns in NAMESPACES:
            started.append(NodeProcesses(nodes=LOCKSTEP_PAIR, namespace=ns, log_dir=logs))
            started[-1].start()
        # An optimiser that spreads each CMA-ES generation over both pairs.
        parameters = {'whip_optimizer': {'worker_namespaces': f'[{", ".join(NAMESPACES)}]',
                                         'output_dir': str(output_dir)}}
        started.append(NodeProcesses(parameters, nodes=OPTIMISER, log_dir=logs))
        started[-1].start()
        yield started
    finally:
        for processes in started:
            processes.stop()


def test_episodes_spread_over_namespaced_pairs_equal_a_serial_run(pairs):
    jobs = [(TABLE1[t], target_position(t)) for t in (6, 3, 1, 4)]
    with ros_node('whip_workers_test') as node:
        deadline = time.monotonic() + 20.0
        wanted = {(name, ns) for ns in NAMESPACES
                  for name in ('whip_plant', 'impedance_controller')}
        while not wanted <= set(node.get_node_names_and_namespaces()):
            assert time.monotonic() < deadline, 'namespaced pairs not discovered'
            time.sleep(0.2)
        spread = NodeEpisodePool(node, NAMESPACES, control_period=1e-3).run_all(jobs)
    serial = [EpisodeRunner(control_period=1e-3).run(Movement.from_params(p), xyz)
              for p, xyz in jobs]
    strip = lambda r: {k: v for k, v in r.as_dict().items() if k != 'wall_s'}  # noqa: E731
    assert [strip(r) for r in spread] == [strip(r) for r in serial]


def test_the_optimiser_spreads_cma_es_generations_over_the_pairs_as_a_serial_search(
        pairs, tmp_path):
    request = Optimise.Request(target=6, max_evaluations=12, backend='nodes',
                               control_period=1e-3, optimiser='cma-es', seed=4,
                               log_name='spread.jsonl')
    with ros_node('whip_workers_optimise') as node:
        answer = optimise(node, request, timeout_s=300.0)
    assert answer.success, answer.message
    serial = local_search(6, 12, tmp_path / 'serial.jsonl', control_period=1e-3,
                          spec=SearchSpec('cma-es', 4))
    logged = [[json.loads(line) for line in Path(path).read_text().splitlines()[1:]]
              for path in (answer.log_path, tmp_path / 'serial.jsonl')]
    assert [(r['params'], r['l_star']) for r in logged[0]] == \
        [(r['params'], r['l_star']) for r in logged[1]]
    assert answer.evaluations == serial.evaluations == 12
