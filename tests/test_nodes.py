"""The real ROS graph: plant, controller and optimiser nodes in separate processes."""
from collections import Counter
import json
from pathlib import Path
import signal
import subprocess
import threading
import time

from helpers import local_search, wait_for_joint_states
import imageio_ffmpeg
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
import pytest
from whip_bag.bag import decode_messages
from whip_common.lockstep import wait_until
from whip_common.movement import Movement
from whip_common.services import call
from whip_common.study import TABLE1
from whip_common.targets import target_position
from whip_common.timing import to_nanoseconds
from whip_msgs.msg import Submovement
from whip_msgs.srv import Optimise, RunEpisode, SetMovement
from whip_optimizer.node_episodes import EpisodeFailed, NodeEpisodes
from whip_search.episode import EpisodeRunner
from whip_search.primitives import primitive
from whip_search.target_search import SearchSpec
from whip_tools.ros_client import optimise

COMMAND_TIMEOUT = 1.0
ROW3, ROW6 = Movement.from_params(TABLE1[3]), Movement.from_params(TABLE1[6])
# Richer movements: a second submovement overlapping the first; a stiffness that varies.
TWO_SUBMOVEMENTS = primitive('double').movement(
    [*TABLE1[6], 1.2, -0.6, 0.4, 0.8, 0.35, 0.3])
VARYING_STIFFNESS = primitive('impedance').movement([*TABLE1[6], 0.8, -1.2, 1.5])
BEYOND_MOVEMENT = Path(__file__).parents[1] / 'docs' / 'beyond' / 'target6-movement.json'


def node_parameters(output_dir):
    return {'whip_plant': {'command_timeout': COMMAND_TIMEOUT}}


def wait_for_nodes(client, names, timeout_s=20.0):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if set(names) <= set(client.get_node_names()):
            return True
        time.sleep(0.2)
    return False


def test_discovery_and_one_episode(nodes, client):
    assert wait_for_nodes(client, ['whip_plant', 'impedance_controller', 'whip_optimizer'])
    result = NodeEpisodes(client, control_period=1e-3).run(ROW3, target_position(3))
    assert result.hit and result.l_star == 0.0


@pytest.mark.parametrize('period', [1e-4, 1e-3])
@pytest.mark.parametrize('target, movement', [(6, ROW6), (3, ROW3)])
def test_distributed_episode_equals_in_process_bit_for_bit(client, period, target, movement):
    xyz = target_position(target)
    distributed = NodeEpisodes(client, control_period=period).run(movement, xyz).as_dict()
    in_process = EpisodeRunner(control_period=period).run(movement, xyz).as_dict()
    distributed.pop('wall_s'), in_process.pop('wall_s')
    assert distributed == in_process       # exact floats: L*, time of closest approach, steps


@pytest.mark.parametrize('period', [1e-4, 1e-3])
@pytest.mark.parametrize('target', [3, 6])
def test_command_delay_one_through_the_nodes_equals_in_process_bit_for_bit(
        client, period, target):
    """Return a driver's one-tick command delay, in lockstep: deterministic and equal."""
    movement, xyz = Movement.from_params(TABLE1[target]), target_position(target)
    delayed = NodeEpisodes(client, control_period=period, command_delay_ticks=1)
    distributed = delayed.run(movement, xyz).as_dict()
    in_process = EpisodeRunner(control_period=period, command_delay_ticks=1).run(
        movement, xyz).as_dict()
    distributed.pop('wall_s'), in_process.pop('wall_s')
    assert distributed == in_process and distributed['provenance']['command_delay_ticks'] == 1
    undelayed = EpisodeRunner(control_period=period).run(movement, xyz).as_dict()
    undelayed.pop('wall_s')
    assert (undelayed['l_star'], undelayed['closest_time']) != \
        (in_process['l_star'], in_process['closest_time'])


# Each movement at one period (the study's, a robot's 1 kHz): the tick loop is the same.
@pytest.mark.parametrize('movement, period', [(TWO_SUBMOVEMENTS, 1e-4),
                                              (VARYING_STIFFNESS, 1e-3)],
                         ids=['two-submovements', 'varying-stiffness'])
def test_richer_movements_through_the_nodes_equal_in_process_bit_for_bit(client, period,
                                                                         movement):
    xyz = target_position(6)
    distributed = NodeEpisodes(client, control_period=period).run(movement, xyz).as_dict()
    in_process = EpisodeRunner(control_period=period).run(movement, xyz).as_dict()
    distributed.pop('wall_s'), in_process.pop('wall_s')
    assert distributed == in_process
    # and the extension changed the episode (it is not the study's movement in disguise)
    study = EpisodeRunner(control_period=period).run(ROW6, xyz).as_dict()
    study.pop('wall_s')
    assert study != in_process


def test_the_stored_target6_movement_hits_through_the_nodes(client):
    result = subprocess.run(['whip', 'episode', '--target', '6', '--movement',
                             str(BEYOND_MOVEMENT), '--backend', 'nodes', '--json'],
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    assert json.loads(result.stdout.splitlines()[-1])['l_star'] == 0.0


def test_optimise_service_runs_cma_es_on_a_richer_primitive_as_in_process(client, tmp_path):
    request = Optimise.Request(target=6, max_evaluations=3, backend='nodes', control_period=1e-3,
                               optimiser='cma-es', seed=2, primitive='double')
    answer = optimise(client, request, timeout_s=120.0)
    assert answer.success, answer.message
    local = local_search(6, 3, tmp_path / 'local.jsonl', control_period=1e-3,
                         spec=SearchSpec('cma-es', 2, 'double'))
    assert answer.evaluations == local.evaluations == 3 and len(answer.params) == 15
    assert list(answer.params) == local.params and answer.l_star == local.l_star
    settings = json.loads(Path(answer.log_path).read_text().splitlines()[0])['settings']
    assert (settings['optimiser'], settings['seed'], settings['primitive']) == \
        ('pycma CMA-ES', 2, 'double')


def test_optimise_service_matches_the_in_process_search(client, tmp_path):
    request = Optimise.Request(target=3, max_evaluations=3, backend='nodes', control_period=1e-3)
    seen = []
    answer = optimise(client, request, on_progress=seen.append, timeout_s=120.0)
    assert answer.success, answer.message
    local = local_search(3, 3, tmp_path / 'local.jsonl', control_period=1e-3)
    assert answer.evaluations == local.evaluations == 3
    assert list(answer.params) == local.params and answer.l_star == local.l_star
    assert answer.hit == local.hit
    assert wait_until(lambda: len(seen) == 3, 5.0), seen
    assert [e.number for e in seen] == [1, 2, 3]


BEST_OF_TWO = dict(target=3, max_evaluations=2, control_period=1e-3, record='best',
                   bag_name='best-of-two')


@pytest.fixture(scope='module')
def best_of_two(client):
    """Return the answer of a search that records its best episode (made once, for its tests)."""
    answer = optimise(client, Optimise.Request(**BEST_OF_TWO), timeout_s=120.0)
    assert answer.success, answer.message
    return answer


def test_optimise_records_the_best_episode_as_a_readable_bag(client, output_dir, best_of_two):
    request, answer = Optimise.Request(**BEST_OF_TWO), best_of_two
    assert answer.bag_path == str(output_dir / 'best-of-two')
    messages = list(decode_messages(answer.bag_path))                    # all decode
    counts = Counter(topic for topic, _, _ in messages)
    with open(Path(answer.bag_path) / 'best-of-two.mcap', 'rb') as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        decoded = Counter(c.topic for _, c, _, _ in reader.iter_decoded_messages())
    assert decoded == counts
    # Exactly the best episode: one joint state and one command per tick, starting at q0i.
    movement = Movement.from_params(answer.params)
    episode = EpisodeRunner(control_period=1e-3).run(movement, target_position(3))
    ticks = -(-episode.steps // 10)
    states = [m for topic, _, m in messages if topic == '/joint_states']
    # A state the controller did not answer in time is sent again (under load), the same.
    assert len({to_nanoseconds(m.header.stamp) for m in states}) == ticks
    assert counts['/torque_command'] <= counts['/joint_states'] <= ticks + 10
    assert list(states[0].position) == list(movement.initial)
    assert counts['/whip_state'] == counts['/whip_markers'] > 0 and counts['/clock'] > 0
    # Log time is simulation time: the bag spans the strike (2.1 s), not the lockstep's wall
    # time (about a quarter of it). A message's log time is the latest /clock the recorder
    # took before it (rosbag2's rule), so under load a batch can carry a clock a few ticks on.
    log_times = [t for topic, t, _ in messages if topic == '/joint_states']
    stamps = [to_nanoseconds(m.header.stamp) for m in states]
    span = stamps[-1] - stamps[0]
    assert abs((log_times[-1] - log_times[0]) - span) <= 0.02 * span
    again = optimise(client, request, timeout_s=30.0)        # never overwrites a bag
    assert not again.success and 'exists already' in again.message
    escape = Optimise.Request(target=3, max_evaluations=1, record='best', bag_name='../out')
    refused = optimise(client, escape, timeout_s=30.0)
    assert not refused.success and 'not a path' in refused.message


def test_an_in_process_recording_holds_the_messages_of_the_nodes_bag(best_of_two, tmp_path):
    """`whip reproduce --record`'s bag of an episode is the nodes' bag of it, to the message."""
    from whip_tools.episode_bag import EPISODE_TOPICS, record_episode
    movement = Movement.from_params(best_of_two.params)
    _, path = record_episode(EpisodeRunner(control_period=1e-3), movement, target_position(3),
                             tmp_path / 'in-process')

    def content(bag):
        found = {}
        for topic, _, message in decode_messages(bag, EPISODE_TOPICS):
            if topic == '/clock':
                found.setdefault(topic, []).append(to_nanoseconds(message.clock))
            elif topic == '/whip_markers':
                found.setdefault(topic, []).append(len(message.markers))
            else:
                stamp = to_nanoseconds(message.header.stamp)
                body = ([(p.x, p.y, p.z) for p in message.nodes] if topic == '/whip_state' else
                        [list(message.effort)] + ([list(message.position),
                                                    list(message.velocity)]
                                                   if topic == '/joint_states' else
                                                   [message.movement_id]))
                entries = found.setdefault(topic, [])
                if not entries or entries[-1] != (stamp, body):    # a state sent again
                    entries.append((stamp, body))
        return found
    recorded, nodes = content(path), content(best_of_two.bag_path)
    for topic in EPISODE_TOPICS:
        assert recorded[topic] == nodes[topic], topic


def test_whip_report_renders_the_recorded_throw_to_video(best_of_two, tmp_path):
    bag = Path(best_of_two.bag_path)
    run = subprocess.run(['whip', 'report', str(bag), '--video', '--out', str(tmp_path)],
                         capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr
    frames = [m for m in decode_messages(bag, ('/whip_state', '/whip_markers'))
              if m[0] == '/whip_state']
    for name in ('best-of-two-throw.mp4', 'best-of-two-throw-slow4x.mp4'):
        reader = imageio_ffmpeg.read_frames(str(tmp_path / name))
        meta = next(reader)
        assert meta['size'] == (640, 480)
        count = sum(1 for _ in reader)
        assert 2 <= count <= len(frames)          # up to the closest approach
    assert (tmp_path / 'best-of-two-frame.png').stat().st_size > 10_000


@pytest.mark.parametrize('fields, reason', [
    (dict(target=9), 'unknown target'),
    (dict(target=0, target_xyz=[1.0, 2.0]), 'three finite'),
    (dict(target=0, target_xyz=[1.0, float('nan'), 0.0]), 'three finite'),
    (dict(target=3, backend='gpu'), 'unknown backend'),
    (dict(target=3, control_period=float('nan')), 'control_period'),
    (dict(target=3, control_period=10.0), 'control_period must be in'),
    (dict(target=3, control_period=1e-9), 'control_period must be in'),
    (dict(target=0, target_xyz=[1e300, 0.0, 0.0]), 'out of reach'),
    (dict(target=3, log_name='missing.jsonl', resume=True), 'to resume'),
    (dict(target=3, optimiser='nelder-mead'), 'unknown optimiser'),
    (dict(target=3, primitive='quadruple'), 'unknown primitive'),
    (dict(target=3, log_name='x' * 5000), '(5000 characters)'),
    (dict(target=3, log_name='x' * 5000 + '.jsonl', resume=True), '(5006 characters)'),
    (dict(target=3, optimiser='x' * 5000), '(5000 characters)'),
    (dict(target=3, primitive='x' * 5000), '(5000 characters)'),
    (dict(target=3, backend='x' * 5000), '(5000 characters)'),
])
def test_optimise_refuses_malformed_requests_and_keeps_serving(client, fields, reason):
    answer = optimise(client, Optimise.Request(**fields), timeout_s=30.0)
    assert not answer.success and reason in answer.message
    assert len(answer.message) < 400, answer.message        # a long name is cut


def movement_request(initial, final, duration, target=(2.0, 0.0, 0.0), period=1e-3,
                     scale=(), later=()):
    request = RunEpisode.Request(target=list(target), control_period=period)
    request.movement.initial, request.movement.final = initial, final
    request.movement.duration = duration
    request.movement.stiffness_scale = list(scale)
    request.movement.submovements = [Submovement(target=g, duration=d, onset=t)
                                     for g, d, t in later]
    return request


@pytest.mark.parametrize('request_, reason', [
    (movement_request([0.0] * 4, [0.0] * 4, float('nan')), 'finite'),
    (movement_request([0.0] * 3, [0.0] * 4, 0.5), 'initial posture needs 4'),
    (movement_request([0.0] * 5, [0.0] * 3, 0.5), 'initial posture needs 4'),   # not 5 + 3 = 8
    (movement_request([0.0] * 4, [0.0] * 3, 0.5), 'final posture needs 4'),
    (movement_request([0.0] * 4, [0.0] * 4, 0.0), 'positive'),
    (movement_request([0.0] * 4, [0.0] * 4, -1.0), 'positive'),
    (movement_request([0.0] * 4, [0.0] * 4, 0.5, target=(1.0, 2.0)), 'three finite'),
    (movement_request([0.0] * 4, [0.0] * 4, 0.5, period=1.5e-4), 'multiple'),
    (movement_request([0.0] * 4, [0.0] * 4, 0.5, period=10.0), 'control_period must be in'),
    (movement_request([0.0] * 4, [0.0] * 4, 0.5, target=(1e300, 0.0, 0.0)), 'out of reach'),
    (movement_request([0.0] * 4, [0.0] * 4, 0.5, scale=[9.0, 1.0]), 'stability guard'),
    (movement_request([0.0] * 4, [0.0] * 4, 0.5, later=[([0.0] * 3, 0.5, 0.1)]),
     '4 joint angles'),
])
def test_plant_refuses_malformed_episodes_and_keeps_serving(client, request_, reason):
    plant = client.create_client(RunEpisode, '/whip_plant/run_episode')
    answer = call(plant, request_, 30.0)
    assert not answer.success and reason in answer.message
    controller = client.create_client(SetMovement, '/impedance_controller/set_movement')
    refused = call(controller, SetMovement.Request(movement=request_.movement), 30.0)
    if reason not in ('three finite', 'multiple', 'control_period must be in', 'out of reach'):
        assert not refused.success and reason in refused.message
    assert NodeEpisodes(client, control_period=1e-3).run(ROW3, target_position(3)).hit


def test_killed_controller_fails_the_episode_within_the_timeout(nodes, client):
    episodes = NodeEpisodes(client, control_period=1e-4)
    outcome = {}

    def run():
        start = time.monotonic()
        try:
            episodes.run(ROW6, target_position(6))
        except EpisodeFailed as error:
            outcome['error'] = str(error)
        outcome['seconds'] = time.monotonic() - start

    worker = threading.Thread(target=run)
    worker.start()
    wait_for_joint_states(client, 200, 30.0)                 # mid-episode
    nodes.processes['impedance_controller'].send_signal(signal.SIGKILL)
    killed_at = time.monotonic()
    worker.join(timeout=30.0)
    assert not worker.is_alive()
    assert 'no torque command' in outcome.get('error', ''), outcome
    assert time.monotonic() - killed_at < COMMAND_TIMEOUT + 5.0
    nodes.start_node('impedance_controller')
    nodes.activate(['impedance_controller'])
    assert NodeEpisodes(client, control_period=1e-3).run(ROW3, target_position(3)).hit
