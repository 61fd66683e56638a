"""DIRECT-L: the search machinery on a cheap objective, and Table 1 row 3 end to end."""
import json
import os
import signal
import subprocess

import pytest
from whip_common.lockstep import wait_until
from whip_common.study import TABLE1
from whip_search.primitives import LOWER_BOUNDS, UPPER_BOUNDS
from whip_search.search import direct_l, start_point


def test_starts_at_the_midpoint_and_respects_the_budget():
    seen = []

    def bowl(params):
        seen.append(params)
        return sum((p - 0.1) ** 2 for p in params) + 1.0, False

    result = direct_l(bowl, max_evaluations=50)
    assert result.evaluations == 50 == len(seen)
    assert seen[0] == pytest.approx(start_point())
    assert all(lo <= p <= hi
               for params in seen for p, lo, hi in zip(params, LOWER_BOUNDS, UPPER_BOUNDS))
    assert result.l_star == min(sum((p - 0.1) ** 2 for p in s) + 1.0 for s in seen)


def test_stops_at_the_first_hit():
    calls = []

    def hit_on_third(params):
        calls.append(params)
        return (0.0, True) if len(calls) == 3 else (1.0, False)

    result = direct_l(hit_on_third)
    assert result.evaluations == 3 and result.hit and result.params == calls[2]


def reproduce(*arguments, **options):
    return subprocess.Popen(['whip', 'reproduce', '--target', '3', '--json', *arguments],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=os.environ, **options)


def evaluation_lines(log):
    return [json.loads(line) for line in log.read_text().splitlines()[1:] if line.strip()]


def test_a_killed_target_3_search_resumes_to_table_1_row_3_in_39_evaluations(tmp_path):
    log = tmp_path / 'target3.jsonl'
    first = reproduce('--log', str(log))
    try:
        assert wait_until(lambda: first.poll() is not None or (
            log.exists() and len(evaluation_lines_safe(log)) >= 10), 120.0)
        assert first.poll() is None, first.stderr.read()
        first.send_signal(signal.SIGKILL)
        first.wait(timeout=10)
    finally:
        first.kill()
        first.communicate()
    logged = len(evaluation_lines_safe(log))
    assert 10 <= logged < 39
    rest = reproduce('--log', str(log), '--resume')
    stdout, stderr = rest.communicate(timeout=600)
    assert rest.returncode == 0, stderr
    summary = json.loads(stdout.strip().splitlines()[-1])
    assert summary['target'] == 3 and summary['evaluations'] == 39
    assert summary['replayed'] == logged                 # only the rest was simulated
    assert summary['params'] == pytest.approx(TABLE1[3], abs=1e-3)
    assert summary['l_star'] == 0.0 and summary['hit'] is True
    lines = evaluation_lines(log)                        # every line parses, 1..39, once
    assert [line['evaluation'] for line in lines] == list(range(1, 40))
    assert lines[-1]['hit'] and lines[-1]['params'] == summary['params']
    assert json.loads(log.read_text().splitlines()[0])['settings']['backend'] == 'inprocess'
    assert 'evaluation 39, at most 600' in stderr     # progress: the hit is shown at once
    assert summary['stopped'] == 'hit'
    again = reproduce('--log', str(log), '--resume')     # a finished search stays finished
    stdout, stderr = again.communicate(timeout=120)
    assert again.returncode == 0 and 'finished search' in stderr
    assert json.loads(stdout.strip().splitlines()[-1])['evaluations'] == 39


def evaluation_lines_safe(log):
    """Return the complete evaluation lines of a log being written (a torn last line skipped)."""
    lines = []
    for line in log.read_text().splitlines()[1:]:
        try:
            lines.append(json.loads(line))
        except json.JSONDecodeError:
            break
    return lines


def test_resume_refuses_a_log_of_other_settings(tmp_path):
    from helpers import local_search
    from whip_search.evaluation_log import LogError
    log = tmp_path / 'short.jsonl'
    local_search(3, 2, log, control_period=1e-3)
    with pytest.raises(LogError, match='control_period'):
        local_search(3, 2, log, control_period=2e-3, resume=True)
    with pytest.raises(LogError, match='exists already'):
        local_search(3, 2, log, control_period=1e-3)


def test_a_failing_episode_surfaces_its_own_reason():
    def broken(params):
        raise RuntimeError('controller down')
    with pytest.raises(RuntimeError, match='controller down'):
        direct_l(broken, max_evaluations=5)
