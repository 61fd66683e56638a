"""Progress says "evaluation N, at most M", a line every 5 s without a terminal, and why."""
import io
from types import SimpleNamespace

from whip_tools import progress
from whip_tools.arguments import stop_reason


def evaluation(number, l_star=0.5):
    return SimpleNamespace(number=number, l_star=l_star)


def test_a_short_search_gets_a_line_per_evaluation_without_a_terminal():
    stream = io.StringIO()
    shown = progress.SearchProgress(5, stream)
    for number in range(1, 6):
        shown(evaluation(number))
    lines = stream.getvalue().splitlines()
    assert len(lines) == 5 and 'evaluation 3, at most 5' in lines[2]


def test_a_long_search_gets_a_line_every_five_seconds(monkeypatch):
    clock = [0.0]
    monkeypatch.setattr(progress.time, 'monotonic', lambda: clock[0])
    stream = io.StringIO()
    shown = progress.SearchProgress(600, stream)
    for number in range(1, 101):          # one evaluation a second
        clock[0] += 1.0
        shown(evaluation(number))
    lines = stream.getvalue().splitlines()
    assert len(lines) == 20 and 'evaluation 100, at most 600' in lines[-1]
    shown(evaluation(101, 0.0))           # a hit is shown at once
    assert 'evaluation 101, at most 600' in stream.getvalue().splitlines()[-1]


def test_the_reason_a_search_stopped():
    def result(hit, evaluations):
        return SimpleNamespace(hit=hit, evaluations=evaluations)
    assert stop_reason(result(True, 39), 600) == 'hit'
    assert stop_reason(result(False, 600), 600) == 'budget'
    assert stop_reason(result(False, 12), 600, cancelled=True) == 'cancelled'
    assert stop_reason(result(False, 12), 600) == 'ended'
