"""
More than one host: plant and controller in one network namespace, the optimiser in another.

The namespaces are joined by a veth pair; DDS runs over UDP across the link (no shared
memory). Results must equal the in-process ones bit for bit. The per-tick cost across the
link is printed (`whip bench nodes` measures one host's).
"""
import json
import os
from pathlib import Path
import subprocess
import sys

from helpers import local_search
import pytest
from whip_common.movement import Movement
from whip_common.study import TABLE1
from whip_common.targets import target_position
from whip_search.episode import EpisodeRunner
from whip_tools.launcher import bringup_config, executable, NODES

PERIOD, BUDGET = 1e-3, 3
SUBNET = '10.213.{}.{}'            # the test's own two hosts, inside its own namespaces
CLIENT = Path(__file__).with_name('netns_client.py')


def ip(*arguments, check=True):
    return subprocess.run(['ip', *arguments], capture_output=True, text=True, check=check)


def namespaces_refused() -> str:
    """Why this machine refuses network namespaces ('' where it allows them)."""
    probe = f'whip_probe_{os.getpid()}'
    try:
        ip('netns', 'add', probe)
    except (OSError, subprocess.CalledProcessError) as error:
        reason = (getattr(error, 'stderr', '') or str(error)).strip()
        print(f'network namespaces refused here: {reason}')
        return reason
    ip('netns', 'del', probe, check=False)
    return ''


REFUSED = namespaces_refused()


@pytest.fixture(scope='module')
def hosts():
    """Two namespaces (robot, planner) on one veth link."""
    tag = os.getpid() % 200 + 20
    names = (f'whip_robot_{tag}', f'whip_planner_{tag}')
    addresses = (SUBNET.format(tag, 1), SUBNET.format(tag, 2))
    try:
        ip('netns', 'add', names[0])
        ip('netns', 'add', names[1])
        ip('link', 'add', f'wr{tag}', 'type', 'veth', 'peer', 'name', f'wp{tag}')
        for ns, link, address in zip(names, (f'wr{tag}', f'wp{tag}'), addresses):
            ip('link', 'set', link, 'netns', ns)
            ip('-n', ns, 'addr', 'add', f'{address}/24', 'dev', link)
            ip('-n', ns, 'link', 'set', link, 'up')
            ip('-n', ns, 'link', 'set', 'lo', 'up')
        yield dict(zip(names, addresses)), names
    finally:
        for ns in names:
            ip('netns', 'del', ns, check=False)


def environment(isolated_ros_domain, peer):
    env = dict(os.environ, ROS_DOMAIN_ID=isolated_ros_domain,
               ROS_AUTOMATIC_DISCOVERY_RANGE='SUBNET', ROS_STATIC_PEERS=peer,
               FASTDDS_BUILTIN_TRANSPORTS='UDPv4')           # over the link, not /dev/shm
    env.pop('ROS_LOCALHOST_ONLY', None)
    return env


def node_command(name):
    node = next(n for n in NODES if n.name == name)
    return [executable(node.package, node.executable), '--ros-args', '--params-file',
            str(bringup_config() / node.parameters)]


def run_system(placement, client_ns, env_of, tmp_path):
    """Start plant, controller and optimiser in their namespaces; the client's JSON line."""
    started = []
    try:
        for name, ns in placement.items():
            started.append(subprocess.Popen(['ip', 'netns', 'exec', ns, *node_command(name)],
                                            env=env_of[ns], stdout=subprocess.DEVNULL,
                                            stderr=subprocess.DEVNULL))
        run = subprocess.run(['ip', 'netns', 'exec', client_ns, sys.executable, str(CLIENT),
                              str(PERIOD), str(BUDGET)], env=env_of[client_ns],
                             capture_output=True, text=True, timeout=600)
    finally:
        for process in started:
            process.terminate()
        for process in started:
            try:
                process.wait(timeout=10)
            except subprocess.TimeoutExpired:
                process.kill()
    assert run.returncode == 0, run.stderr[-2000:]
    return json.loads(run.stdout.strip().splitlines()[-1])


@pytest.mark.skipif(bool(REFUSED), reason=f'network namespaces refused here: {REFUSED}')
def test_plant_and_controller_on_one_host_optimiser_on_another(
        hosts, isolated_ros_domain, tmp_path):
    addresses, (robot, planner) = hosts
    env_of = {robot: environment(isolated_ros_domain, addresses[planner]),
              planner: environment(isolated_ros_domain, addresses[robot])}
    for env in env_of.values():
        env['WHIP_ROOT'] = str(tmp_path)
    across = run_system({'whip_plant': robot, 'impedance_controller': robot,
                         'whip_optimizer': planner}, planner, env_of, tmp_path)
    # The lockstep itself across the link: the controller beside the optimiser.
    lockstep_across = run_system({'whip_plant': robot, 'impedance_controller': planner,
                                  'whip_optimizer': planner}, planner, env_of, tmp_path)
    runner = EpisodeRunner(control_period=PERIOD)
    local = runner.run(Movement.from_params(TABLE1[6]), target_position(6)).as_dict()
    ticks = -(-local['steps'] // round(PERIOD / 1e-4))
    runs = {'optimiser across the link, lockstep on the robot host (UDP)': across,
            'lockstep across the link: plant | controller + optimiser (UDP)': lockstep_across}
    for label, run in runs.items():
        print(f'\n{label}: {run["episode_seconds"]:.3f} s for {ticks} lockstep ticks at '
              f'{PERIOD * 1e3:.0f} ms, {run["episode_seconds"] / ticks * 1e6:.0f} us a tick, '
              f'{(run["episode_seconds"] - local["wall_s"]) / ticks * 1e6:.0f} us of it '
              f'messaging (in-process {local["wall_s"]:.3f} s)')
    local.pop('wall_s')
    search = local_search(3, BUDGET, tmp_path / 'local.jsonl', control_period=PERIOD)
    for run in runs.values():
        remote = dict(run['episode'])
        remote.pop('wall_s')
        assert remote == local                                        # bit for bit
        assert run['search']['status'] == 'succeeded'
        assert run['search']['evaluations'] == search.evaluations == BUDGET
        assert run['search']['params'] == search.params
        assert run['search']['l_star'] == search.l_star
