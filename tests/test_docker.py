"""
The image and compose file for real: docker/Dockerfile built, the three nodes as containers.

Builds whip:test with scripts/docker-build.sh (the engine's cache makes a second build
seconds), starts docker/compose.yaml's plant, controller and optimiser on the host network
in a domain of their own, and checks searches through them from the host and from the
client container against in-process, a SIGKILLed plant container (reported by name,
restarted by the engine, the search's result unchanged) and the bag on the volume. Skipped,
saying why, where no container engine answers (`.ci/run` starts one).
"""
import json
import os
from pathlib import Path
import shutil
import signal
import subprocess
import threading
import time

import pytest
from whip_common.lockstep import wait_until
from whip_optimizer.target_search import TargetSearch
from whip_optimizer.workers import in_process_episodes

ROOT = Path(__file__).resolve().parents[1]
IMAGE = 'whip:test'
PROJECT = 'whiptest'
PERIOD = 1e-3
REPORTED_WITHIN = 3.0      # s from a container's death to the user's report
SERVICES = ('plant', 'controller', 'optimiser')


def engine_problem():
    """Why no container engine can be used here, or None."""
    if not shutil.which('docker'):
        return 'no docker command (scripts/docker-engine.sh start installs and starts one)'
    info = subprocess.run(['docker', 'info'], capture_output=True, text=True, timeout=60)
    if info.returncode != 0:
        return f'the docker engine does not answer: {info.stderr.strip().splitlines()[-1:]}'
    return None


def compose_command() -> list:
    v2 = subprocess.run(['docker', 'compose', 'version'], capture_output=True, timeout=30)
    return ['docker', 'compose'] if v2.returncode == 0 else ['docker-compose']


ENGINE_PROBLEM = engine_problem()
# Where no engine answers, the module is skipped with the reason (pytest -rs prints it).
# Last and alone: .ci/run builds its image meanwhile, and its restarts are timed.
pytestmark = [pytest.mark.alone,
              pytest.mark.skipif(ENGINE_PROBLEM is not None,
                                 reason=f'no container engine: {ENGINE_PROBLEM}')]


@pytest.fixture(scope='module')
def image():
    started = time.monotonic()
    build = subprocess.run(['bash', str(ROOT / 'scripts' / 'docker-build.sh'), IMAGE],
                           capture_output=True, text=True, timeout=2400)
    assert build.returncode == 0, build.stdout[-3000:] + build.stderr[-3000:]
    print(f'image {IMAGE} built in {time.monotonic() - started:.0f} s')
    return IMAGE


@pytest.fixture(scope='module')
def system(image, isolated_ros_domain, tmp_path_factory):
    """Start the three containers, wait until healthy; always take them down."""
    runs = tmp_path_factory.mktemp('runs')
    env = {**os.environ, 'WHIP_IMAGE': image, 'WHIP_RUNS': str(runs),
           'WHIP_UID': str(os.getuid()), 'WHIP_GID': str(os.getgid()),
           'WHIP_CONTROL_PERIOD': str(PERIOD)}
    compose = compose_command() + ['-p', PROJECT, '-f', str(ROOT / 'docker' / 'compose.yaml')]

    def run(*words, timeout=300, **variables):
        """Run a compose command; `variables` fill the compose file's ${...} (on the host)."""
        return subprocess.run(compose + list(words), env={**env, **variables},
                              capture_output=True, text=True, timeout=timeout)
    try:
        up = run('up', '-d')
        assert up.returncode == 0, up.stderr
        assert wait_until(lambda: health(run) == ['healthy'] * 3, 180.0, poll_s=1.0), \
            health(run)
        yield run, runs
    finally:
        down = run('down', timeout=120)
        left = subprocess.run(['docker', 'ps', '-aq', '--filter',
                               f'label=com.docker.compose.project={PROJECT}'],
                              capture_output=True, text=True, timeout=30).stdout.split()
        assert down.returncode == 0 and not left, (down.stderr, left)


def container(run, service: str) -> str:
    return run('ps', '-q', service).stdout.strip()


def health(run) -> list:
    states = []
    for service in SERVICES:
        ident = container(run, service)
        states.append(subprocess.run(
            ['docker', 'inspect', '--format', '{{.State.Health.Status}}', ident],
            capture_output=True, text=True, timeout=30).stdout.strip() if ident else 'none')
    return states


def in_process(budget, directory):
    with in_process_episodes(PERIOD) as episodes:
        return TargetSearch(target=3, episodes=episodes, budget=budget,
                            log_path=directory / f'in-process-{budget}.jsonl').run()


def same(summary: dict, local) -> bool:
    return (summary['evaluations'], summary['params'], summary['l_star']) == \
        (local.evaluations, local.params, local.l_star)


def host_search(budget: int, log_name: str, *options):
    """`whip optimise` on the host; stderr lines collected with their times as they come."""
    search = subprocess.Popen(['whip', 'optimise', '--target', '3', '--max-evaluations',
                               str(budget), '--log-name', log_name, '--json', *options],
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    lines = []
    reader = threading.Thread(target=lambda: lines.extend((time.monotonic(), line)
                                                          for line in search.stderr),
                              daemon=True)
    reader.start()
    return search, lines, reader


def finish(search, reader, timeout_s=600):
    """Wait for the search; its stdout (a JSON line). Its stderr is the reader's alone."""
    # communicate() would read stderr too, taking lines (and newlines) from the reader
    try:
        search.wait(timeout_s)
        stdout = search.stdout.read()
    finally:
        search.kill()
        search.wait()
    reader.join(10)
    return stdout


@pytest.mark.timeout(3000)
def test_a_search_through_the_containers_from_the_host_and_the_client(system, tmp_path):
    run, runs = system
    search, lines, reader = host_search(3, 'from-host.jsonl', '--record', 'best',
                                        '--bag-name', 'from-host')
    stdout = finish(search, reader)
    assert search.returncode == 0, ''.join(line for _, line in lines)
    local = in_process(3, tmp_path)
    assert same(json.loads(stdout.splitlines()[-1]), local)
    client = run('run', '--rm', 'optimise', timeout=600, WHIP_EVALUATIONS='3',
                 WHIP_LOG_NAME='from-client.jsonl')
    assert client.returncode == 0, client.stderr
    assert same(json.loads(client.stdout.strip().splitlines()[-1]), local)
    assert (runs / 'from-client.jsonl').exists()
    from rosbags.rosbag2 import Reader  # the bag, read on the host
    with Reader(runs / 'from-host') as bag:
        counts = {c.topic: c.msgcount for c in bag.connections}
    assert counts['/joint_states'] > 100 and counts['/whip_state'] > 0, counts


@pytest.mark.timeout(900)
def test_a_killed_plant_container_is_reported_restarted_and_the_result_unchanged(system,
                                                                                 tmp_path):
    run, _ = system
    budget = 5
    search, lines, reader = host_search(budget, 'killed-plant.jsonl')
    try:
        assert wait_until(lambda: search.poll() is not None or
                          any('evaluation 2,' in line for _, line in lines), 300.0), lines
        assert search.poll() is None, lines                    # mid-search
        plant = container(run, 'plant')
        pid = int(subprocess.run(['docker', 'inspect', '--format', '{{.State.Pid}}', plant],
                                 capture_output=True, text=True, timeout=30).stdout)
        os.kill(pid, signal.SIGKILL)           # a crash, not `docker kill` (a manual stop)
        killed_at = time.monotonic()
        stdout = finish(search, reader)
    finally:
        search.kill()
    reported = next((t for t, line in lines if 'whip_plant stopped' in line), None)
    said = ''.join(f'{t - killed_at:+.2f} s {line}' for t, line in lines)
    assert reported is not None and reported - killed_at < REPORTED_WITHIN, said
    restarts = subprocess.run(['docker', 'inspect', '--format', '{{.RestartCount}}', plant],
                              capture_output=True, text=True, timeout=30).stdout.strip()
    assert int(restarts) >= 1
    assert search.returncode == 0, lines
    assert same(json.loads(stdout.splitlines()[-1]), in_process(budget, tmp_path))
