"""
`whip ros` on the real graph, and README's node-by-node block run as a user types it.

The block between README's `<!-- node by node -->` markers starts the three nodes one by
one with `whip ros run`, brings both lifecycle nodes to active, sets a parameter and makes
a service call and an action goal: each line is run here as written, and the results are
checked against in-process searches.
"""
import json
import os
from pathlib import Path
import re
import shlex
import signal
import subprocess
import threading
import time

from helpers import interrupt
import readme
from whip_search.pool import in_process_episodes
from whip_search.target_search import TargetSearch
import yaml

ROOT = Path(__file__).resolve().parents[1]
PERIOD = 0.001


def readme_block() -> list:
    """Return the commands of README's node-by-node block (this test's shell is sourced)."""
    return [line for line in readme.block('node by node') if not line.startswith('. ')]


def whip(*words, timeout=120, check=True):
    run = subprocess.run(['whip', *words], capture_output=True, text=True, timeout=timeout)
    if check:
        assert run.returncode == 0, run.stderr
    return run


def in_process(budget, directory):
    with in_process_episodes(PERIOD) as episodes:
        search = TargetSearch(target=3, episodes=episodes, budget=budget,
                              log_path=directory / f'in-process-{budget}.jsonl')
        return search.run()


def yaml_after(text: str, heading: str) -> dict:
    """Return the YAML printed after a heading line ('response:', 'Result:')."""
    return yaml.safe_load(text.split(heading, 1)[1].split('\n\n')[0])


def test_readmes_node_by_node_block_runs_here_as_written(isolated_ros_domain, tmp_path):
    commands = readme_block()
    assert [c.split()[:3] for c in commands if c.startswith('whip ros run')] == [
        ['whip', 'ros', 'run']] * 3
    started, logs = [], []
    env = {**os.environ, 'WHIP_ROOT': str(tmp_path)}          # the optimiser's runs/ here
    try:
        for command in commands:
            words = shlex.split(command.rstrip('&').strip())
            if command.endswith('&'):                 # a node, in the background
                logs.append((tmp_path / f'{words[4]}.log').open('w'))
                started.append(subprocess.Popen(words, cwd=ROOT, env=env, stdout=logs[-1],
                                                stderr=subprocess.STDOUT))
                continue
            run = subprocess.run(words, cwd=ROOT, env=env, capture_output=True, text=True,
                                 timeout=240)
            assert run.returncode == 0, (command, run.stderr)
            if 'service call /optimise' in command:
                served = yaml_after(run.stdout, 'response:')
                local = in_process(3, tmp_path)
                assert served['evaluations'] == local.evaluations == 3
                assert served['params'] == local.params and served['l_star'] == local.l_star
            if 'action send_goal' in command:
                assert run.stdout.count('Feedback:') == 2, run.stdout
                assert 'Goal finished with status: SUCCEEDED' in run.stdout
                result = yaml_after(run.stdout, 'Result:')
                local = in_process(2, tmp_path)
                assert result['params'] == local.params and result['evaluations'] == 2
        assert all(p.poll() is None for p in started)
    finally:
        for process in started:
            process.send_signal(signal.SIGINT)
        for log in logs:                  # shown by pytest when the test fails
            log.close()
            lines = Path(log.name).read_text().splitlines()[-15:]
            print(f'--- {Path(log.name).name}, last lines:', *lines, sep='\n')
        for process in started:
            try:
                assert process.wait(5) == 0
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait()
                raise


def graph_listing(*lines: str, timeout_s: float = 60.0) -> str:
    """Return README's `whip ros nodes` output once it lists `lines` (or at the deadline)."""
    deadline = time.monotonic() + timeout_s
    while True:
        graph = whip(*readme.argv('whip ros nodes')[1:]).stdout
        if all(line in graph for line in lines) or time.monotonic() > deadline:
            return graph


def test_the_verbs_see_the_running_system(nodes, tmp_path):
    graph = graph_listing('/whip_plant [active]', '/impedance_controller [active]')
    assert '/whip_plant [active]' in graph and '/impedance_controller [active]' in graph, graph
    for line in ('/optimise: whip_msgs/action/Optimise', '/strike: whip_msgs/action/Strike',
                 '/whip_plant/run_episode: whip_msgs/srv/RunEpisode',
                 '/joint_states: sensor_msgs/msg/JointState'):
        assert line in graph, line
    urdf = whip('ros', 'topic', 'echo', '/robot_description', '--once', '--field', 'data')
    assert '<robot' in urdf.stdout
    assert whip('ros', 'lifecycle', 'get', '/whip_plant').stdout.strip() == 'active [3]'
    assert whip('ros', 'param', 'set', '/whip_plant', 'control_period', '0.001').stdout \
        .strip() == 'Set parameter successful'
    assert whip('ros', 'param', 'get', '/whip_plant', 'control_period').stdout.strip() == \
        'Double value is: 0.001'
    refused = whip('ros', 'param', 'set', '/whip_plant', 'control_period', '0.00015',
                   check=False)
    assert refused.returncode == 1 and refused.stderr.count('\n') == 1
    assert refused.stderr.startswith('whip ros param: setting parameter failed:') and \
        'multiple' in refused.stderr
    dump = yaml.safe_load(whip('ros', 'param', 'dump', '/impedance_controller').stdout)
    assert len(dump['/impedance_controller']['ros__parameters']['stiffness']) == 16
    names = whip('ros', 'param', 'list', '/whip_optimizer').stdout.split()
    assert 'output_dir' in names and 'restart_timeout' in names


def test_topic_hz_measures_a_rate_and_bad_requests_get_one_line(client):
    from std_msgs.msg import String
    publisher = client.create_publisher(String, '/verbs_rate', 10)
    stop, sent = threading.Event(), []

    def publish():
        while not stop.wait(0.05):              # 20 Hz, or what a loaded machine allows
            publisher.publish(String(data='x'))
            sent.append(time.monotonic())
    threading.Thread(target=publish, daemon=True).start()
    try:
        run = whip('ros', 'topic', 'hz', '/verbs_rate', '--count', '60', timeout=60)
    finally:
        stop.set()
    rates = [float(r) for r in re.findall(r'average rate: ([0-9.]+)', run.stdout)]
    # The rate the publisher kept over the last 60 messages hz can have seen.
    kept = 59 / (sent[-1] - sent[-60])
    assert rates and 0.8 * kept < rates[-1] < 1.25 * kept, (kept, run.stdout)
    bad = whip('ros', 'service', 'call', '/optimise', 'whip_msgs/srv/Optimise',
               '{target: 3, budget: 5}', check=False)
    assert bad.returncode == 2 and bad.stderr.count('\n') == 1
    assert 'no field' in bad.stderr and 'max_evaluations' in bad.stderr
    bad = whip('ros', 'service', 'call', '/optimise', 'whip_msgs/srv/Optimise', '{target: [',
               check=False)
    assert bad.returncode == 2 and bad.stderr.startswith('whip ros service: not YAML')


def test_bag_info_agrees_with_rosbags(tmp_path):
    from rosbags.rosbag2 import Reader
    from whip_bag.bag import BagWriter
    bag = tmp_path / 'b'
    writer = BagWriter(bag, {'/a': 'std_msgs/msg/String', '/b': 'std_msgs/msg/String'})
    from rclpy.serialization import serialize_message
    from std_msgs.msg import String
    for k in range(7):
        writer.write('/a' if k % 3 else '/b', 1_000_000_000 + k * 1000,
                     serialize_message(String(data=str(k))))
    writer.close()
    info = whip('bag', 'info', str(bag)).stdout
    with Reader(bag) as reader:
        for connection in reader.connections:
            assert f'Topic: {connection.topic} | Type: {connection.msgtype} | Count: ' \
                   f'{connection.msgcount} |' in info
        assert f'Messages:          {reader.message_count}' in info
        assert f'Duration:          {(reader.end_time - reader.start_time) / 1e9:.9f}s' in info
    missing = whip('bag', 'info', str(tmp_path / 'none'), check=False)
    assert missing.returncode == 2 and missing.stderr.startswith('whip bag info:')



def test_whip_up_overrides_reach_the_nodes_and_a_bad_one_is_refused(isolated_ros_domain,
                                                                     tmp_path, monkeypatch):
    from whip_common.targets import target_position
    from whip_search.episode import EpisodeRunner
    from whip_search.primitives import DEFAULT_PRIMITIVE, PRIMITIVES
    params = [0.5] * 9
    # A domain of its own: the module's nodes (the `nodes` fixture's) run on the module's.
    monkeypatch.setenv('ROS_DOMAIN_ID', str((int(isolated_ros_domain) + 30) % 101 + 1))
    up = subprocess.Popen(['whip', 'up', '--nodes', 'whip_plant', 'impedance_controller',
                           '-p', f'whip_plant:control_period:={PERIOD}'],
                          stderr=subprocess.PIPE, text=True,
                          env={**os.environ, 'WHIP_ROOT': str(tmp_path)})
    try:
        ready = threading.Timer(90.0, up.kill)       # a deadline for the line below
        ready.start()
        assert up.stderr.readline().startswith('running whip_plant, impedance_controller')
        ready.cancel()
        served = json.loads(whip('episode', '--backend', 'nodes', '--target', '3', '--json',
                                 '--params', *map(str, params)).stdout)
    finally:
        interrupt(up, 10)
    movement = PRIMITIVES[DEFAULT_PRIMITIVE].movement(params)
    local = EpisodeRunner(control_period=PERIOD).run(movement, target_position(3))
    assert served['l_star'] == local.l_star and served['steps'] == local.steps
    refused = whip('up', '--nodes', 'whip_plant', '-p', 'whip_plant:control_period:=0.00015',
                   check=False, timeout=60)
    assert refused.returncode != 0 and 'multiple' in refused.stderr
    assert 'Traceback' not in refused.stderr
