"""With nothing running, a command says within 2 s what it waits for, then what to start."""
import shutil
import signal
import subprocess
import time

import pytest

pytestmark = pytest.mark.alone                 # said within 2 s: timed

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


def test_ctrl_c_interrupts_a_command_started_with_sigint_ignored(isolated_ros_domain):
    # A script's background job inherits SIGINT ignored; the command still stops on it.
    command = subprocess.Popen([shutil.which('whip'), *CASES[1][0]], stderr=subprocess.PIPE,
                               stdout=subprocess.DEVNULL, text=True,
                               preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_IGN))
    try:
        first = command.stderr.readline()          # it waits: the moment to interrupt it
        command.send_signal(signal.SIGINT)
        rest = command.communicate(timeout=20)[1]
    finally:
        command.kill()
        command.wait()
    assert first.startswith('whip episode: waiting for'), first
    assert command.returncode == 130 and rest.strip() == 'whip episode: interrupted', rest
