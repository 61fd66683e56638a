"""An atlas built on a two-node Ray cluster is the atlas built in one process."""
import os
from pathlib import Path
import shutil
import signal
import socket
import subprocess
import tempfile
import time

import numpy as np
import pytest
from whip_strike.atlas import Atlas

MOVEMENTS = 8            # two batches of space filling and edge search with --movements 8
PERIOD = '0.001'


def free_port() -> int:
    with socket.socket() as probe:
        probe.bind(('127.0.0.1', 0))
        return probe.getsockname()[1]


def processes_of(marker: str) -> list:
    """Return the pids whose command line names `marker` (the cluster's own temp dir)."""
    found = []
    for entry in Path('/proc').iterdir():
        try:
            if entry.name.isdigit() and marker in (entry / 'cmdline').read_text():
                found.append(int(entry.name))
        except OSError:
            continue
    return found


@pytest.fixture
def cluster():
    """Start a Ray head and a second Ray node here, one CPU each; end them after the test."""
    if shutil.which('ray') is None:
        pytest.fail('ray (requirements.txt) is not installed')
    temp = tempfile.mkdtemp(prefix='ray-', dir='/tmp')        # short: socket paths
    env = {**os.environ, 'RAY_AUTH_MODE': 'disabled', 'RAY_USAGE_STATS_ENABLED': '0'}
    port = free_port()
    common = ['--node-ip-address=127.0.0.1', '--num-cpus=1', '--disable-usage-stats']
    try:
        subprocess.run(['ray', 'start', '--head', f'--port={port}', f'--temp-dir={temp}',
                        '--include-dashboard=false', *common], env=env, check=True,
                       capture_output=True, timeout=120)
        subprocess.run(['ray', 'start', f'--address=127.0.0.1:{port}', *common], env=env,
                       check=True, capture_output=True, timeout=120)
        yield f'127.0.0.1:{port}', env
    finally:
        for pid in processes_of(temp):
            os.kill(pid, signal.SIGKILL)
        deadline = time.monotonic() + 10
        while processes_of(temp) and time.monotonic() < deadline:
            time.sleep(0.1)
        shutil.rmtree(temp, ignore_errors=True)


def nodes_alive(address: str, env) -> int:
    code = ('import ray; ray.init(address="%s", logging_level="ERROR"); '
            'print(sum(n["Alive"] for n in ray.nodes()))' % address)
    run = subprocess.run(['python', '-c', code], env=env, capture_output=True, text=True,
                         timeout=120)
    assert run.returncode == 0, run.stderr
    return int(run.stdout.split()[-1])


def build(out, *options, env=None):
    run = subprocess.run(['whip', 'atlas', 'build', '--out', str(out), '--movements',
                          str(MOVEMENTS), '--control-period', PERIOD, '--json', *options],
                         capture_output=True, text=True, timeout=280, env=env)
    assert run.returncode == 0, run.stderr
    return Atlas.read(out)


def test_an_atlas_built_on_two_ray_nodes_is_the_one_built_in_one_process(cluster, tmp_path):
    address, env = cluster
    assert nodes_alive(address, env) == 2
    here = build(tmp_path / 'here.npz', '--workers', '1')
    there = build(tmp_path / 'there.npz', '--address', address, env=env)
    assert here.size == there.size == MOVEMENTS and there.meta['complete']
    assert there.sha256 == here.sha256 and there.params == here.params
    assert np.array_equal(there.movements, here.movements)
    assert np.array_equal(there.distances, here.distances)
    assert np.array_equal(there.direction_reach, here.direction_reach)
