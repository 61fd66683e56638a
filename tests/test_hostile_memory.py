"""
Oversized messages from a peer leave no node holding their memory.

A peer (tests/hostile_peer.py, a process of its own) sends what no arm sends: joint states
and torque commands of millions of values, movements of 100,000 submovements, whip frames
of 80,000 nodes during a strike. Each is refused, the node's resident memory comes back
within BOUND_MB of what it was idle, and the next episode is the in-process one.
"""
import json
import subprocess

from helpers import one_movement_atlas, outcome, Peer, strike_command
import pytest
from whip_common.lockstep import wait_until
from whip_common.movement import Movement
from whip_common.study import EPISODE_DURATION, TABLE1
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



ATLAS = 'one.npz'


def strike(log: str, output_dir):
    """Start `whip strike --backend nodes` at TARGET, one throw, on the one-movement atlas."""
    if not (output_dir / ATLAS).exists():
        one_movement_atlas(output_dir / ATLAS, PERIOD, EPISODE_DURATION)
    return subprocess.Popen(strike_command(TARGET, ATLAS, log, max_throws=1),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def ended(process, timeout_s=240):
    """Return (exit code, the JSON it printed or None, its stderr) of a strike once it ends."""
    try:
        out, err = process.communicate(timeout=timeout_s)
    finally:
        process.kill()
    lines = out.splitlines()
    return process.returncode, json.loads(lines[-1]) if lines else None, err


def test_oversized_frames_during_a_strike_leave_the_optimiser_as_a_clean_strike_did(
        nodes, episodes, in_process, output_dir):
    optimiser = nodes.processes['whip_optimizer']
    code, clean, err = ended(strike('clean.jsonl', output_dir))
    assert code == 0 and clean['throws'] == 1, err
    idle = rss_mb(optimiser)                     # what a strike leaves: the atlas, its models
    peak = [idle]
    attacked = strike('attacked.jsonl', output_dir)
    try:
        with Peer('huge-frames', '--count', '400', '--size', '80000', '--seconds', '120') \
                as peer:
            wait_until(lambda: peak.append(rss_mb(optimiser)) or
                       peer.process.poll() is not None, 180.0, poll_s=0.05)
            assert peer.finish(10) == 400
    finally:
        code, _, err = ended(attacked)
    # Its frames are dropped; the throw is refused, naming the peer, if it still writes.
    assert code == 0 or 'hostile_peer' in err, err
    assert max(peak) - idle > REACHED_MB, 'the optimiser never took the frames'
    came_back = wait_until(lambda: rss_mb(optimiser) - idle <= BOUND_MB, SETTLE_S, poll_s=0.5)
    above = rss_mb(optimiser) - idle
    assert came_back, f'whip_optimizer: {above:.0f} MB above its {idle:.0f} MB after a strike'
    assert outcome(episodes.run(MOVEMENT, TARGET)) == in_process and not nodes.dead()
    print(f'huge-frames: whip_optimizer {idle:.0f} MB after a strike, '
          f'{max(peak) - idle:+.0f} MB at the most, {above:+.0f} MB after')
