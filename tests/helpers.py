"""What several test modules share that is not a fixture."""
from pathlib import Path
import subprocess
import sys

from whip_search.pool import in_process_episodes
from whip_search.target_search import SearchSpec, TargetSearch


def local_search(target, budget, log_path, control_period=None, spec=SearchSpec(),
                 workers: int = 1, resume: bool = False, should_stop=None):
    """Return the in-process search the nodes' results are compared with."""
    with in_process_episodes(control_period, workers) as episodes:
        return TargetSearch(target=target, episodes=episodes, budget=budget, spec=spec,
                            log_path=log_path, resume=resume).run(should_stop=should_stop)


def wait_for_joint_states(client, count: int, timeout_s: float) -> None:
    """
    Return once `count` joint states of an episode have come: the plant is mid-episode.

    They are taken by a participant of their own, ended and gone from `client`'s graph
    before this returns. Over shared memory (which rmw_fastrtps always uses with discovery
    kept to LOCALHOST) a plant killed while it writes into a participant's port can leave
    that port's lock taken, and every sender to that participant then stalls a second per
    try (boost's timeout): a client that took the joint states itself saw a live optimiser
    lapse and its result come seconds late.
    """
    from sensor_msgs.msg import JointState
    from whip_common.lockstep import wait_until
    from whip_tools.ros_client import ros_node
    states = []
    with ros_node('whip_test_observer') as observer:
        name = observer.get_name()
        observer.create_subscription(JointState, '/joint_states', states.append, 100)
        assert wait_until(lambda: len(states) >= count, timeout_s), 'no episode running'
        assert wait_until(lambda: name in client.get_node_names(), 5.0)
    assert wait_until(lambda: name not in client.get_node_names(), 5.0), f'{name} lingers'


PEER = Path(__file__).with_name('hostile_peer.py')


class Peer:
    """The hostile peer process, ended (and waited for) on leaving."""

    def __init__(self, mode, *options):
        self.process = subprocess.Popen([sys.executable, str(PEER), mode, *options],
                                        stdout=subprocess.PIPE, text=True)

    def __enter__(self):
        assert self.process.stdout.readline().strip() == 'ready'
        return self

    def finish(self, timeout=60) -> int:
        """Return how many it sent, once it ends (`said` holds all it printed)."""
        self.said, _ = self.process.communicate(timeout=timeout)
        return int(self.said.split()[-1])

    def __exit__(self, *exc):
        if self.process.poll() is None:
            self.process.kill()
        self.process.wait(10)
