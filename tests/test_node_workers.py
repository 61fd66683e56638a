"""Several plant and controller pairs in their own namespaces, episodes spread over them."""
import time

import pytest
from whip_common.movement import Movement
from whip_optimizer.episode import EpisodeRunner
from whip_tools.launcher import LOCKSTEP_PAIR, NodeProcesses
from whip_optimizer.node_episodes import NodeEpisodePool
from whip_tools.ros_client import ros_node
from whip_analysis.table1 import TABLE1
from whip_optimizer.targets import target_position

NAMESPACES = ('/worker0', '/worker1')


@pytest.fixture(scope='module')
def pairs(isolated_ros_domain, tmp_path_factory):
    logs = tmp_path_factory.mktemp('worker-logs')
    started = [NodeProcesses(nodes=LOCKSTEP_PAIR, namespace=ns, log_dir=logs).start()
               for ns in NAMESPACES]
    yield started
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
        spread = NodeEpisodePool(node, NAMESPACES, control_period=1e-3).map(jobs)
    serial = [EpisodeRunner(control_period=1e-3).run(Movement.from_params(p), xyz)
              for p, xyz in jobs]
    strip = lambda r: {k: v for k, v in r.as_dict().items() if k != 'wall_s'}  # noqa: E731
    assert [strip(r) for r in spread] == [strip(r) for r in serial]
