"""
Oversized messages from a peer leave no node holding their memory.

A peer (tests/hostile_peer.py, a process of its own) sends what no arm sends: joint states
and torque commands of millions of values, movements of 100,000 submovements. Each is
refused, the node's resident memory comes back within BOUND_MB of what it was idle, and
the next episode is the in-process one.
"""
from helpers import outcome, Peer
import pytest
from whip_common.lockstep import wait_until
from whip_common.movement import Movement
from whip_common.study import TABLE1
from whip_common.targets import target_position
from whip_search.episode import EpisodeRunner

# Ten 52 MB messages and 700 MB of a node's RSS load the machine: beside them, two
# clean-clone runs had other modules' load-sensitive checks fail (a liveliness lapse, a
# foreign writer seen late).
pytestmark = pytest.mark.alone

PERIOD = 0.001
MOVEMENT = Movement.from_params(TABLE1[3])
TARGET = target_position(3)
BOUND_MB = 50.0         # above a node's idle RSS, after an attack (issue: "bounded memory")
SETTLE_S = 20.0         # s for a node to let go of what it was sent
REACHED_MB = 10.0       # a node's RSS rises at least this much while it takes them


def node_parameters(output_dir):
    return {'whip_plant': {'control_period': PERIOD}}


def rss_mb(process) -> float:
    """Return the resident memory of a node's process (MB)."""
    with open(f'/proc/{process.pid}/status') as status:
        kb = next(int(line.split()[1]) for line in status if line.startswith('VmRSS:'))
    return kb / 1024


@pytest.fixture(scope='module')
def in_process():
    return outcome(EpisodeRunner(control_period=PERIOD).run(MOVEMENT, TARGET))


@pytest.fixture(scope='module')
def idle(nodes, episodes, in_process):
    """Each node's RSS after an episode: what an attack's must come back to."""
    assert outcome(episodes.run(MOVEMENT, TARGET)) == in_process
    return {name: rss_mb(process) for name, process in nodes.processes.items()}


@pytest.mark.parametrize('mode, node, size', [
    ('huge-states', 'impedance_controller', '6500000'),     # 52 MB a joint state
    ('huge-commands', 'whip_plant', '6500000'),              # 52 MB a torque command
    ('huge-movements', 'impedance_controller', '100000'),    # 5 MB a set_movement request
])
def test_oversized_messages_leave_no_node_holding_their_memory(nodes, episodes, in_process,
                                                               idle, mode, node, size):
    process = nodes.processes[node]
    peak = [idle[node]]
    with Peer(mode, '--count', '10', '--size', size, '--seconds', '120') as peer:
        wait_until(lambda: peak.append(rss_mb(process)) or peer.process.poll() is not None,
                   180.0, poll_s=0.05)
        assert peer.finish(10) == 10
    assert max(peak) - idle[node] > REACHED_MB, f'{node} never took the messages'
    came_back = wait_until(lambda: rss_mb(process) - idle[node] <= BOUND_MB, SETTLE_S,
                           poll_s=0.5)
    above = rss_mb(process) - idle[node]
    assert came_back, f'{node}: {above:.0f} MB above its idle {idle[node]:.0f} MB'
    assert outcome(episodes.run(MOVEMENT, TARGET)) == in_process and not nodes.dead()
    print(f'{mode}: {node} idle {idle[node]:.0f} MB, {max(peak) - idle[node]:+.0f} MB at '
          f'the most, {above:+.0f} MB after')

