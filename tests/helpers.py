"""What several test modules share that is not a fixture."""
from pathlib import Path
import signal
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


COMPARED = ('l_star', 'hit', 'closest_node', 'closest_time', 'steps', 'end_time')
UNTIMED = ('wall_s', 'planning_s')


def outcome(result) -> dict:
    """Return what an episode's result says of the episode itself: no times, no ids."""
    return {k: getattr(result, k) for k in COMPARED}


def one_movement_atlas(path: Path, control_period: float, duration: float):
    """Write and return an atlas of one movement, Table 1's target 3."""
    from whip_common.movement import Movement
    from whip_common.study import TABLE1
    from whip_strike.atlas import Atlas, summarise
    from whip_strike.simulator import Simulator
    atlas = Atlas({'primitive': 'single', 'control_period': control_period})
    sweep = Simulator(control_period=control_period, duration=duration).sweep(
        Movement.from_params(TABLE1[3]))
    atlas.add(TABLE1[3], 0, summarise(sweep.positions, False))
    atlas.write(path)
    return atlas


def untimed(records):
    """Return log records without times; a throw's frames as the in-process log keeps them."""
    from whip_common.episodes import digest
    found = []
    for record in records:
        record = {k: v for k, v in record.items() if k not in UNTIMED}
        if 'frames' in record:                  # over the nodes: the frames themselves
            record['frames_sha256'] = digest(record.pop('frames'))
        found.append(record)
    return found


def strike_command(target, atlas: str, log: str, max_throws: int = 4) -> list:
    """Return the argv of `whip strike --backend nodes` at `target` (x, y, z), JSON out."""
    return ['whip', 'strike', '--backend', 'nodes', '--target', ','.join(map(str, target)),
            '--atlas', atlas, '--max-throws', str(max_throws), '--log', log, '--json']


def strike_over_the_nodes(target, atlas: str, log: str, max_throws: int = 4):
    """Return the JSON of `whip strike --backend nodes` at `target` (x, y, z), and its stderr."""
    import json
    run = subprocess.run(strike_command(target, atlas, log, max_throws),
                         capture_output=True, text=True, timeout=280)
    assert run.returncode == 0, run.stderr
    return json.loads(run.stdout.splitlines()[-1]), run.stderr


def set_parameter(client, node: str, name: str, value):
    """Set parameter `name` of node `node` (its name); return rcl's SetParametersResult."""
    from rcl_interfaces.srv import SetParameters
    from rclpy.parameter import Parameter
    from whip_common.services import call
    service = client.create_client(SetParameters, f'/{node}/set_parameters')
    request = SetParameters.Request(parameters=[Parameter(name, value=value).to_parameter_msg()])
    try:
        return call(service, request, 10.0).results[0]
    finally:
        client.destroy_client(service)


def interrupt(process, timeout_s: float = 15.0):
    """Stop `process` with SIGINT, killed if it outlives `timeout_s`; return its exit code."""
    process.send_signal(signal.SIGINT)
    try:
        return process.wait(timeout_s)
    except subprocess.TimeoutExpired:
        process.kill()
        process.wait()
        return None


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


def from_the_executor(client, send):
    """Call `send()` in the client's executor thread (rclpy files a future only after sending)."""
    from whip_common.lockstep import wait_until
    box = []
    client.executor.create_task(lambda: box.append(send()))
    assert wait_until(lambda: box, 10.0)
    return box[0]


def answered(futures, timeout_s) -> int:
    """Return how many of `futures` are done within `timeout_s` (all, or the deadline)."""
    from whip_common.lockstep import wait_until
    wait_until(lambda: all(f.done() for f in futures), timeout_s)
    return sum(f.done() for f in futures)


PEER = Path(__file__).with_name('hostile_peer.py')


class Peer:
    """The hostile peer process, ended (and waited for) on leaving."""

    def __init__(self, mode, *options):
        self.process = subprocess.Popen([sys.executable, str(PEER), mode, *options],
                                        stdout=subprocess.PIPE, text=True)

    def __enter__(self):
        said = self.process.stdout.readline().strip()
        # A peer that died before `ready` says how (its status; a crash's traceback above).
        assert said == 'ready', f'the peer said {said!r}; exit status {self.process.poll()}'
        return self

    def finish(self, timeout=60) -> int:
        """Return how many it sent, once it ends (`said` holds all it printed)."""
        self.said, _ = self.process.communicate(timeout=timeout)
        return int(self.said.split()[-1])

    def __exit__(self, *exc):
        if self.process.poll() is None:
            self.process.kill()
        self.process.wait(10)
