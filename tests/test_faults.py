"""
Faults with real processes and SIGKILL: a node killed mid-episode, `whip up` killed.

A death is reported within REPORTED_WITHIN by the node's own name (its liveliness lapses
after LEASE_S and is confirmed after CONFIRM_S, whatever the DDS participant lease; a dead
controller mid-episode also meets the plant's command timeout); nothing hangs; no log line
is lost or torn; the system serves again once the node is restarted; with `whip up
--respawn` a search whose plant or controller dies ends as if it had not been
interrupted.
"""
import json
import os
from pathlib import Path
import signal
import subprocess
import threading
import time

from helpers import interrupt, local_search, wait_for_joint_states
import pytest
from whip_common.episodes import EpisodeFailed
from whip_common.liveliness import CONFIRMED_WITHIN
from whip_common.lockstep import wait_until
from whip_common.movement import Movement
from whip_common.services import LOOK_EVERY, ServiceFailed
from whip_common.study import TABLE1
from whip_common.targets import target_position
from whip_msgs.action import Optimise
from whip_optimizer.node_episodes import NodeEpisodes
from whip_tools.launcher import LOCKSTEP_PAIR, NodeProcesses, NODES
from whip_tools.launcher import node_parameters as node_parameters_for
from whip_tools.ros_client import OptimiseGoal, RESULT_GRACE_S, ros_node

PERIOD = 1e-3
COMMAND_TIMEOUT = 1.0
REPORTED_WITHIN = 3.0     # s from a death to the user's report (the bound)
# The paths to a report: the liveliness lease and a look at the pending call (for the
# optimiser, also the grace its result has), or the plant's command timeout (a dead
# controller in mid-episode), whichever comes first; both inside it.
assert CONFIRMED_WITHIN + LOOK_EVERY + RESULT_GRACE_S < REPORTED_WITHIN
assert COMMAND_TIMEOUT < REPORTED_WITHIN
STARTED_NODES = NODES


def node_parameters(output_dir):
    return {'whip_plant': {'command_timeout': COMMAND_TIMEOUT}}


def evaluations(log: Path) -> list:
    """Every evaluation line of a log: each must parse (none torn), numbered 1..N."""
    lines = [json.loads(line) for line in log.read_text().splitlines()]
    assert 'settings' in lines[0]
    numbers = [line['evaluation'] for line in lines[1:]]
    assert numbers == list(range(1, len(numbers) + 1))
    return lines[1:]


class Search:
    """An optimise goal run in a thread; what the user would see, with times."""

    def __init__(self, client, log_name, budget=600, target=6, resume=False):
        self.reports = []                                  # (time, line)
        goal = Optimise.Goal(target=target, max_evaluations=budget, control_period=PERIOD,
                             log_name=log_name, resume=resume)
        self.goal = OptimiseGoal(client, goal, report=lambda line: self.reports.append(
            (time.monotonic(), line)))
        self.outcome = {}
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _run(self):
        try:
            self.outcome['result'] = self.goal.run(900.0)
        except ServiceFailed as error:
            self.outcome['error'] = str(error)
        self.outcome['ended'] = time.monotonic()

    def report_about(self, name):
        """Return the time of the first report line naming `name`, or None."""
        return next((t for t, line in self.reports if name in line), None)

    def finish(self, timeout_s):
        self.thread.join(timeout=timeout_s)
        assert not self.thread.is_alive(), 'the search hangs'
        self.goal.destroy()


def mid_episode(client, evaluations_done, log, timeout_s=120.0):
    """Wait until `evaluations_done` are logged and joint states of the next one flow."""
    assert wait_until(lambda: log.exists() and len(log.read_text().splitlines())
                      > evaluations_done, timeout_s)
    wait_for_joint_states(client, 100, 30.0)


@pytest.mark.parametrize('victim', ['impedance_controller', 'whip_plant'])
def test_a_node_killed_mid_episode_is_reported_by_name_and_the_system_serves_again(
        nodes, client, output_dir, victim):
    log = output_dir / f'killed-{victim}.jsonl'
    search = Search(client, log.name)
    try:
        mid_episode(client, 3, log)
        nodes.processes[victim].send_signal(signal.SIGKILL)
        killed_at = time.monotonic()
        search.finish(REPORTED_WITHIN + 30.0)
        result = search.outcome.get('result')
        assert result is not None and search.goal.status == 'aborted', (search.outcome,
                                                                        search.reports)
        assert victim in result.message, result.message         # the user's report
        assert search.outcome['ended'] - killed_at < REPORTED_WITHIN, result.message
        # Each death or return said names the victim (a loaded machine may also say that
        # the goal waited for the action server: that is no report of a peer).
        peers = [line for _, line in search.reports if 'waiting for' not in line]
        assert all(victim in line for line in peers), search.reports
        # Complete, numbered, none torn; the failed search reports what its log holds.
        assert result.evaluations == len(evaluations(log)) >= 3, result.message
    finally:
        nodes.start_node(victim)
        nodes.activate([victim])
    again = Search(client, f'after-{victim}.jsonl', budget=2, target=3)
    again.finish(120.0)
    assert 'result' in again.outcome, again.outcome
    assert again.outcome['result'].evaluations == 2 and again.goal.status == 'succeeded'


def test_a_killed_optimiser_is_reported_by_name_and_its_search_resumes(
        nodes, client, output_dir, tmp_path):
    budget = 6
    log = output_dir / 'killed-opt.jsonl'
    search = Search(client, log.name, budget)
    try:
        mid_episode(client, 3, log)
        nodes.processes['whip_optimizer'].send_signal(signal.SIGKILL)
        killed_at = time.monotonic()
        search.finish(REPORTED_WITHIN + 30.0)
        assert 'whip_optimizer stopped' in search.outcome.get('error', ''), search.outcome
        assert search.outcome['ended'] - killed_at < REPORTED_WITHIN
        logged = len(evaluations(log))
        assert 3 <= logged < budget
    finally:
        nodes.start_node('whip_optimizer')
    resumed = Search(client, log.name, budget, resume=True)
    resumed.finish(300.0)
    assert 'result' in resumed.outcome, (resumed.outcome, resumed.reports)
    result = resumed.outcome['result']
    assert resumed.goal.status == 'succeeded', result.message
    assert [e['evaluation'] for e in evaluations(log)] == list(range(1, budget + 1))
    uninterrupted = local_search(6, budget, tmp_path / 'whole.jsonl', control_period=PERIOD)
    assert result.evaluations == uninterrupted.evaluations == budget
    assert list(result.params) == uninterrupted.params
    assert result.l_star == uninterrupted.l_star


def test_a_death_right_after_the_first_check_is_counted(nodes, client):
    """
    A node killed just after a new watch first heard it is seen dead.

    check_active waits until the watch has heard the pair; the lapse that follows within
    LEASE_S is the node's own (it was once taken for a respawned node's old process).
    """
    episodes = NodeEpisodes(client, control_period=PERIOD, restart_timeout=0.5)
    episodes.check_active()
    try:
        nodes.processes['impedance_controller'].send_signal(signal.SIGKILL)
        with pytest.raises(EpisodeFailed, match='impedance_controller stopped and did not come '
                                                'back within 0.5 s'):
            episodes.run(Movement.from_params(TABLE1[3]), target_position(3))
    finally:
        nodes.start_node('impedance_controller')
        nodes.activate(['impedance_controller'])


def children(pid: int) -> dict:
    """{pid: command line} of a process's children."""
    found = {}
    for stat in Path('/proc').glob('[0-9]*/stat'):
        try:
            fields = stat.read_text().rsplit(')', 1)[1].split()
            if int(fields[1]) == pid:
                found[int(stat.parent.name)] = (stat.parent / 'cmdline').read_bytes()
        except OSError:
            continue
    return found


def alive(pid: int) -> bool:
    try:
        state = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()[0]
    except OSError:
        return False
    return state != 'Z'


def whip_up(domain, *options, preexec_fn=None):
    """`whip up` on its own domain; returns (process, the seconds it took to say running)."""
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain))
    start = time.monotonic()
    up = subprocess.Popen(['whip', 'up', '--control-period', str(PERIOD), *options], env=env,
                          stderr=subprocess.PIPE, text=True, preexec_fn=preexec_fn)
    line = up.stderr.readline()                   # "running ..." once all are active
    assert line.startswith('running'), line + up.stderr.read()
    return up, time.monotonic() - start


def test_whip_up_in_a_scripts_background_stops_on_sigint(isolated_ros_domain):
    """`whip up &` in a script: the shell leaves SIGINT ignored; `kill -INT` still stops all."""
    domain = (int(isolated_ros_domain) + 20) % 101 + 1
    up, _ = whip_up(domain, preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_IGN))
    try:
        nodes = list(children(up.pid))
        up.send_signal(signal.SIGINT)
        assert up.wait(timeout=10) == 0
        assert not any(alive(pid) for pid in nodes)      # each stopped by its own Ctrl-C
    finally:
        up.kill()
        up.wait()


def test_whip_up_refuses_duplicates_and_its_nodes_die_with_it(isolated_ros_domain):
    domain = int(isolated_ros_domain) % 101 + 1
    up, ready_s = whip_up(domain)
    try:
        second = subprocess.run(['whip', 'up'], env=dict(os.environ, ROS_DOMAIN_ID=str(domain)),
                                capture_output=True, text=True, timeout=60)
        assert second.returncode == 1 and 'already running' in second.stderr, second.stderr
        assert 'whip_plant' in second.stderr and second.stderr.count('\n') == 1
        nodes = list(children(up.pid))
        assert len(nodes) == 3
        up.send_signal(signal.SIGKILL)
        up.wait(timeout=10)
        assert wait_until(lambda: not any(alive(pid) for pid in nodes), 5.0), \
            [pid for pid in nodes if alive(pid)]
    finally:
        up.kill()
        up.wait()


@pytest.mark.parametrize('realtime', [None, 1.0])
def test_nodes_stopped_by_sigint_after_an_episode_exit_cleanly(isolated_ros_domain, tmp_path,
                                                                 realtime):
    """Ctrl-C, a node's normal stop: exit status 0, no abort from a thread left waiting."""
    namespace = '/sigint'                        # beside the module's nodes
    parameters = node_parameters_for(realtime=realtime)
    # The whole episode whatever the misses (a run of 21 happens on this VM under load), and
    # whatever a loaded machine's delays: a controller starved of CPU for 1 s failed it.
    parameters.setdefault('whip_plant', {}).update(max_consecutive_misses=100000,
                                                   command_timeout=10.0)
    with NodeProcesses(parameters, nodes=LOCKSTEP_PAIR,
                       namespace=namespace, log_dir=tmp_path) as processes, \
            ros_node('whip_sigint_test') as node:
        NodeEpisodes(node, control_period=PERIOD, realtime_factor=realtime or 0.0,
                     namespace=namespace).run(Movement.from_params(TABLE1[3]),
                                              target_position(3))
    assert {name: processes.exit_reason(name) for name in processes.processes} == {
        'whip_plant': 'exit status 0', 'impedance_controller': 'exit status 0'}
    logs = ''.join(log.read_text() for log in tmp_path.glob('*.log'))
    assert 'terminate called' not in logs


@pytest.mark.parametrize('victim, executable', [('whip_plant', b'plant_node'),
                                                ('impedance_controller',
                                                 b'impedance_controller')])
def test_with_respawn_a_search_survives_a_killed_node_with_the_uninterrupted_result(
        isolated_ros_domain, tmp_path, victim, executable):
    domain = (int(isolated_ros_domain) + 40) % 101 + 1
    budget = 5
    up, _ = whip_up(domain, '--respawn')
    supervisor = []                                       # (time, line) of whip up's stderr
    threading.Thread(target=lambda: supervisor.extend((time.monotonic(), line)
                                                      for line in up.stderr),
                     daemon=True).start()
    try:
        os.environ['ROS_DOMAIN_ID'], saved = str(domain), os.environ['ROS_DOMAIN_ID']
        try:
            with ros_node('whip_respawn_test') as client:
                search = Search(client, f'respawn-{victim}-{os.getpid()}.jsonl', budget)
                wait_for_joint_states(client, 300, 60.0)      # mid-episode
                pid = next(p for p, cmd in children(up.pid).items() if executable in cmd)
                os.kill(pid, signal.SIGKILL)
                killed_at = time.monotonic()
                search.finish(300.0)
        finally:
            os.environ['ROS_DOMAIN_ID'] = saved
        # whip up's supervisor knows first; the client hears of the death (a respawn faster
        # than the liveliness confirmation shows as a new process) and of the return.
        stopped = next((t for t, line in supervisor
                        if line.startswith(f'{victim} stopped unexpectedly')), None)
        assert stopped is not None and stopped - killed_at < REPORTED_WITHIN, supervisor
        assert search.report_about(victim) is not None, search.reports
        assert any('is back' in line for _, line in search.reports), search.reports
        result = search.outcome['result']
        assert search.goal.status == 'succeeded', result.message
        log = Path(result.log_path)
        assert [e['evaluation'] for e in evaluations(log)] == list(range(1, budget + 1))
        uninterrupted = local_search(6, budget, tmp_path / 'whole.jsonl', control_period=PERIOD)
        assert (result.evaluations, list(result.params), result.l_star) == \
            (uninterrupted.evaluations, uninterrupted.params, uninterrupted.l_star)
    finally:
        interrupt(up)
