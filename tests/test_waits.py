"""With nothing running, a command says within 2 s what it waits for, then what to start."""
import shutil
import subprocess
import time

import pytest

CASES = [
    (['optimise', '--target', '3', '--max-evaluations', '1', '--wait', '4'],
     'the action optimise'),
    (['episode', '--backend', 'nodes', '--target', '3', '--params', *['0.5'] * 9],
     'the plant and controller nodes'),
]


@pytest.mark.parametrize('words, waited_for', CASES, ids=[c[0][0] for c in CASES])
def test_a_wait_is_said_within_two_seconds_and_ends_naming_whip_up(isolated_ros_domain,
                                                                     words, waited_for):
    command = subprocess.Popen([shutil.which('whip'), *words], stderr=subprocess.PIPE,
                               stdout=subprocess.DEVNULL, text=True)
    try:
        started = time.monotonic()
        first = command.stderr.readline()          # the line is written as the wait goes on
        said_after = time.monotonic() - started
        rest = command.communicate(timeout=60)[1]
    finally:
        command.kill()
        command.wait()
    assert first.startswith(f'whip {words[0]}: waiting for {waited_for}'), first
    # 2 s of waiting, after the command's own start (imports, a ROS node: ~1-2 s here)
    assert said_after < 6.0, said_after
    assert command.returncode == 1 and '`whip up`' in rest.strip().splitlines()[-1], rest
    assert 'Traceback' not in first + rest
