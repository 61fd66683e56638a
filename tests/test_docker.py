"""
README's container lines for real: `make docker`, then the three nodes as containers.

`make docker` builds whip:latest (scripts/docker-build.sh; the engine's cache makes it
seconds after .ci/run's build); README's `docker compose -f docker/compose.yaml up -d`,
`run --rm optimise` and `down` are then run as a user types them from the repository's
root, with nothing exported but a short budget (a 1 ms plant, 3 evaluations) and the
module's ROS domain, and `docker-compose` where only Compose v1 is installed (Debian 12's).
Searches through them from the host and from the client container are checked against
in-process, a SIGKILLed plant container (reported by name, restarted by the engine, the
search's result unchanged), the bag on the volume, and runs/ written as its owner. Skipped,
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
import readme
from whip_common.lockstep import wait_until
from whip_search.pool import in_process_episodes
from whip_search.target_search import TargetSearch

ROOT = Path(__file__).resolve().parents[1]
RUNS = ROOT / 'runs'                 # the compose file's volume, as README's lines use it
PROJECT = 'docker'                   # compose's name for docker/compose.yaml's project
PERIOD = 1e-3
REPORTED_WITHIN = 3.0      # s from a container's death to the user's report
SERVICES = ('plant', 'controller', 'optimiser')
SHORT = {'WHIP_CONTROL_PERIOD': str(PERIOD), 'WHIP_EVALUATIONS': '3'}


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


# Where no engine answers, the module is skipped (pytest -rs prints the reason). The
# condition is a string, so that pytest evaluates it as each test starts, not when the
# module is collected: .ci/run starts the engine in the background while the suite sets up.
# Last of the parallel part (tests/conftest.py): its report of a death is timed as
# test_faults' are, beside the other worker; alone, its waits for containers cost the suite
# 80 s with the CPU idle.
pytestmark = pytest.mark.skipif('engine_problem() is not None',
                                reason='no container engine answers (`docker info` says why; '
                                'scripts/docker-engine.sh start installs and starts one)')


def compose_line(text: str, **variables) -> subprocess.CompletedProcess:
    """Run README's compose line `text` from the repository's root, as a user types it."""
    words = readme.argv(text)
    if words[:2] == ['docker', 'compose']:
        words = compose_command() + words[2:]
    return subprocess.run(words, cwd=ROOT, env={**os.environ, **SHORT, **variables},
                          capture_output=True, text=True, timeout=600)


@pytest.fixture(scope='module')
def image():
    started = time.monotonic()
    build = subprocess.run(readme.argv('make docker'), cwd=ROOT, capture_output=True,
                           text=True, timeout=2400)
    assert build.returncode == 0, build.stdout[-3000:] + build.stderr[-3000:]
    print(f'image whip:latest built in {time.monotonic() - started:.0f} s')
    return 'whip:latest'


@pytest.fixture(scope='module')
def system(image, isolated_ros_domain):
    """README's `up -d`, until healthy; README's `down` after the module, even on failure."""
    before = set(RUNS.iterdir()) if RUNS.is_dir() else set()
    compose = compose_command() + ['-f', str(ROOT / 'docker' / 'compose.yaml')]

    def run(*words, timeout=300, **variables):
        """Run a compose command; `variables` fill the compose file's ${...} (on the host)."""
        return subprocess.run(compose + list(words), env={**os.environ, **SHORT, **variables},
                              capture_output=True, text=True, timeout=timeout)
    try:
        up = compose_line(readme.line('docker compose -f docker/compose.yaml up -d'))
        assert up.returncode == 0, up.stderr
        assert wait_until(lambda: health(run) == ['healthy'] * 3, 180.0, poll_s=1.0), \
            health(run)
        yield run
    finally:
        down = compose_line(readme.line('docker compose -f docker/compose.yaml down'))
        left = subprocess.run(['docker', 'ps', '-aq', '--filter',
                               f'label=com.docker.compose.project={PROJECT}'],
                              capture_output=True, text=True, timeout=30).stdout.split()
        for path in set(RUNS.iterdir()) - before:          # what the module wrote there
            shutil.rmtree(path) if path.is_dir() else path.unlink()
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
    search, lines, reader = host_search(3, 'from-host.jsonl', '--record', 'best',
                                        '--bag-name', 'from-host')
    stdout = finish(search, reader)
    assert search.returncode == 0, ''.join(line for _, line in lines)
    local = in_process(3, tmp_path)
    assert same(json.loads(stdout.splitlines()[-1]), local)
    client = compose_line(readme.line('docker compose -f docker/compose.yaml run --rm optimise'),
                          WHIP_LOG_NAME='from-client.jsonl')
    assert client.returncode == 0, client.stderr
    assert same(json.loads(client.stdout.strip().splitlines()[-1]), local)
    log = RUNS / 'from-client.jsonl'
    assert (log.stat().st_uid, log.stat().st_gid) == (RUNS.stat().st_uid, RUNS.stat().st_gid)
    from rosbags.rosbag2 import Reader  # the bag, read on the host
    with Reader(RUNS / 'from-host') as bag:
        counts = {c.topic: c.msgcount for c in bag.connections}
    assert counts['/joint_states'] > 100 and counts['/whip_state'] > 0, counts


def test_a_container_writes_runs_as_the_user_who_owns_them(system, tmp_path):
    """A user's clone: runs/ theirs, not root's, and no uid passed to compose."""
    runs = tmp_path / 'runs'
    runs.mkdir()
    os.chown(runs, 4242, 4243)
    run = system
    client = run('run', '--rm', 'optimise', 'bash', '-c', 'touch runs/theirs && id -u && id -g',
                 WHIP_RUNS=str(runs))
    assert client.returncode == 0, client.stderr
    assert client.stdout.split()[-2:] == ['4242', '4243'], client.stdout
    made = runs / 'theirs'
    assert (made.stat().st_uid, made.stat().st_gid) == (4242, 4243)


@pytest.mark.timeout(900)
def test_a_killed_plant_container_is_reported_restarted_and_the_result_unchanged(system,
                                                                                 tmp_path):
    run = system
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
