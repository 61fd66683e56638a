"""DIRECT-L: the search machinery on a cheap objective, and Table 1 row 3 end to end."""
import json
import os
import subprocess

import pytest
from whip_optimizer.search import LOWER_BOUNDS, UPPER_BOUNDS, direct_l, start_point
from whip_analysis.table1 import TABLE1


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


def test_whip_reproduce_target_3_gives_table_1_row_3_in_39_evaluations(tmp_path):
    log = tmp_path / 'target3.jsonl'
    run = subprocess.run(['whip', 'reproduce', '--target', '3', '--json', '--log', str(log)],
                         capture_output=True, text=True, timeout=600, env=os.environ)
    assert run.returncode == 0, run.stderr
    summary = json.loads(run.stdout.strip().splitlines()[-1])
    assert summary['target'] == 3 and summary['evaluations'] == 39
    assert summary['params'] == pytest.approx(TABLE1[3], abs=1e-3)
    assert summary['l_star'] == 0.0 and summary['hit'] is True
    lines = [json.loads(line) for line in log.read_text().splitlines()]
    assert [line['evaluation'] for line in lines] == list(range(1, 40))
    assert lines[-1]['hit'] and lines[-1]['params'] == summary['params']
    assert 'evaluation' in run.stderr      # progress was shown
