"""
`make demo`, README's first command, run as a user types it: Table 1 row 3 through the nodes.

The demo starts the three node processes, searches target 3 through them at the study's
control period until the first hit, and records the best throw. Its evaluation log must be
the in-process search's (docs/paper/logs/target3.jsonl) evaluation for evaluation, and the
bag it leaves in runs/ must be one `whip bag info` describes.
"""
import os
from pathlib import Path
import re
import signal
import subprocess

import pytest
import readme
from whip_search.evaluation_log import read_log

ROOT = Path(__file__).resolve().parents[1]
IN_PROCESS = ROOT / 'docs' / 'paper' / 'logs' / 'target3.jsonl'


def said(stderr: str, heading: str) -> Path:
    """Return the path a line `heading: PATH` of the demo's output names."""
    match = re.search(rf'^{heading}: (\S+)$', stderr, re.M)
    assert match, stderr[-3000:]
    return Path(match.group(1))


@pytest.mark.timeout(900)
def test_make_demo_gives_table_1_row_3_through_the_nodes_and_a_bag(isolated_ros_domain,
                                                                     tmp_path):
    env = {**os.environ, 'WHIP_ROOT': str(tmp_path)}           # its runs/ here
    demo = subprocess.Popen(readme.argv('make demo'), cwd=ROOT, env=env, text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            start_new_session=True)
    try:
        stdout, stderr = demo.communicate(timeout=840)
    finally:
        if demo.poll() is None:
            os.killpg(demo.pid, signal.SIGKILL)
            demo.wait()
    assert demo.returncode == 0, stderr[-3000:]
    assert 'target 3: 39 evaluations of at most 600, stopped at the first hit; ' \
        'L* = 0.0000 m (hit)' in stdout + stderr
    log = said(stderr, 'evaluation log')
    assert log.parent == tmp_path / 'runs'
    (_, through_nodes), (_, in_process) = read_log(log), read_log(IN_PROCESS)
    assert len(through_nodes) == 39
    assert [(r['params'], r['l_star'], r['hit']) for r in through_nodes] == \
        [(r['params'], r['l_star'], r['hit']) for r in in_process]
    bag = said(stderr, 'bag of the best episode')
    assert bag.parent == tmp_path / 'runs'
    info = subprocess.run(['whip', 'bag', 'info', str(bag)], capture_output=True, text=True,
                          timeout=120)
    assert info.returncode == 0, info.stderr
    for topic in ('/joint_states', '/torque_command', '/whip_state'):
        assert topic in info.stdout, info.stdout
