"""Faults with real processes and SIGKILL: a node killed mid-search, `whip up` killed.

The surviving side reports within its timeout and names what is missing; nothing hangs; no
log line is lost or torn; the system serves again once the node is restarted.
"""
import json
import os
import signal
import subprocess
import threading
import time
from pathlib import Path

import pytest
from whip_common.lockstep import wait_until
from whip_common.services import ServiceFailed
from whip_msgs.action import Optimise
from helpers import local_search
from whip_tools.launcher import NodeProcesses
from whip_tools.ros_client import OptimiseGoal, ros_node

PERIOD = 1e-3
COMMAND_TIMEOUT = 1.0
LEASE = 45.0     # s: DDS notices a SIGKILLed participant when its lease runs out (~20 s)


@pytest.fixture(scope='module')
def output_dir(tmp_path_factory):
    return tmp_path_factory.mktemp('fault-searches')


@pytest.fixture(scope='module')
def nodes(isolated_ros_domain, tmp_path_factory, output_dir):
    with NodeProcesses({'whip_optimizer': {'output_dir': output_dir},
                        'whip_plant': {'command_timeout': COMMAND_TIMEOUT}},
                       log_dir=tmp_path_factory.mktemp('fault-logs')) as processes:
        yield processes


@pytest.fixture(scope='module')
def client(nodes):
    with ros_node('whip_fault_test') as node:
        yield node


def evaluations(log: Path) -> list:
    """Every evaluation line of a log: each must parse (none torn), numbered 1..N."""
    lines = [json.loads(line) for line in log.read_text().splitlines()]
    assert 'settings' in lines[0]
    numbers = [line['evaluation'] for line in lines[1:]]
    assert numbers == list(range(1, len(numbers) + 1))
    return lines[1:]


def start_search(client, output_dir, log_name, budget=600, resume=False):
    goal = Optimise.Goal(target=6, max_evaluations=budget, control_period=PERIOD,
                         log_name=log_name, resume=resume)
    search = OptimiseGoal(client, goal)
    outcome = {}

    def run():
        try:
            outcome['result'] = search.run(600.0)
        except ServiceFailed as error:
            outcome['error'] = str(error)
        outcome['ended'] = time.monotonic()

    thread = threading.Thread(target=run, daemon=True)
    thread.start()
    log = output_dir / log_name
    assert wait_until(lambda: log.exists() and len(log.read_text().splitlines()) >= 4, 60.0)
    return search, thread, outcome, log


@pytest.mark.parametrize('victim, words, within', [
    # killed mid-episode: "no torque command ... impedance controller"; killed between
    # episodes: "impedance_controller/set_movement did not answer"
    ('impedance_controller', 'impedance', COMMAND_TIMEOUT + 10.0),
    ('whip_plant', 'whip_plant', LEASE),
])
def test_a_node_killed_mid_search_is_reported_and_the_system_serves_again(
        nodes, client, output_dir, victim, words, within):
    search, thread, outcome, log = start_search(client, output_dir, f'killed-{victim}.jsonl')
    nodes.processes[victim].send_signal(signal.SIGKILL)
    killed_at = time.monotonic()
    thread.join(timeout=within + 15.0)
    assert not thread.is_alive(), 'the search hangs'
    result = outcome.get('result')
    assert result is not None and search.status == 'aborted', outcome
    assert words in result.message, result.message
    assert outcome['ended'] - killed_at < within
    search.destroy()
    evaluations(log)                                   # complete, numbered, none torn
    nodes.start_node(victim)
    nodes.activate([victim])
    again = OptimiseGoal(client, Optimise.Goal(target=3, max_evaluations=2,
                                               control_period=PERIOD))
    assert again.run(120.0).evaluations == 2 and again.status == 'succeeded'
    again.destroy()


def test_a_killed_optimiser_is_reported_and_its_search_resumes(nodes, client, output_dir,
                                                               tmp_path):
    budget = 12
    search, thread, outcome, log = start_search(client, output_dir, 'killed-opt.jsonl',
                                                budget)
    nodes.processes['whip_optimizer'].send_signal(signal.SIGKILL)
    killed_at = time.monotonic()
    thread.join(timeout=LEASE + 15.0)
    assert not thread.is_alive(), 'the client hangs'
    assert 'went away' in outcome.get('error', ''), outcome
    assert outcome['ended'] - killed_at < LEASE
    search.destroy()
    logged = len(evaluations(log))
    assert 3 <= logged < budget
    nodes.start_node('whip_optimizer')
    resumed = OptimiseGoal(client, Optimise.Goal(target=6, max_evaluations=budget,
                                                 control_period=PERIOD,
                                                 log_name='killed-opt.jsonl', resume=True))
    result = resumed.run(300.0)
    resumed.destroy()
    assert resumed.status == 'succeeded', result.message
    assert [e['evaluation'] for e in evaluations(log)] == list(range(1, budget + 1))
    uninterrupted = local_search(6, budget, tmp_path / 'whole.jsonl',
                                      control_period=PERIOD)
    assert result.evaluations == uninterrupted.evaluations == budget
    assert list(result.params) == uninterrupted.params
    assert result.l_star == uninterrupted.l_star


def children(pid: int) -> list:
    found = []
    for stat in Path('/proc').glob('[0-9]*/stat'):
        try:
            fields = stat.read_text().rsplit(')', 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid:
            found.append(int(stat.parent.name))
    return found


def alive(pid: int) -> bool:
    try:
        state = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()[0]
    except OSError:
        return False
    return state != 'Z'


def test_whip_up_refuses_duplicates_and_its_nodes_die_with_it(isolated_ros_domain):
    env = dict(os.environ, ROS_DOMAIN_ID=str(int(isolated_ros_domain) % 101 + 1))
    up = subprocess.Popen(['whip', 'up', '--control-period', str(PERIOD)], env=env,
                          stderr=subprocess.PIPE, text=True)
    try:
        line = up.stderr.readline()                   # "running ..." once all are active
        assert line.startswith('running'), line + up.stderr.read()
        second = subprocess.run(['whip', 'up'], env=env, capture_output=True, text=True,
                                timeout=60)
        assert second.returncode == 1 and 'already running' in second.stderr, second.stderr
        assert 'whip_plant' in second.stderr and second.stderr.count('\n') == 1
        nodes = children(up.pid)
        assert len(nodes) == 3
        up.send_signal(signal.SIGKILL)
        up.wait(timeout=10)
        assert wait_until(lambda: not any(alive(pid) for pid in nodes), 5.0), \
            [pid for pid in nodes if alive(pid)]
    finally:
        up.kill()
        up.wait()
