"""`whip beyond` end to end on a small plan: searches, report, reuse of its logs."""
import json

import pytest
from whip_analysis import beyond, beyond_report
from whip_analysis.beyond import read_run


@pytest.fixture
def small_study(monkeypatch):
    """The study's plan cut to target 3, one seed and a few evaluations a search."""
    for name, value in (('TARGETS', (3,)), ('SEEDS', (1,)), ('PRIMITIVE_SEEDS', (1,)),
                        ('BUDGET', 3),
                        ('DIRECT_L_BUDGET', 4), ('JOINT_MODELS', 2), ('ROBUST_MODELS', 2),
                        ('ROBUST_BUDGET', 2), ('ONE_AT_A_TIME', (0.8, 1.2))):
        monkeypatch.setattr(beyond, name, value)


def test_beyond_searches_reports_and_then_reuses_its_logs(small_study, tmp_path):
    said = []
    out = tmp_path / 'beyond'
    readme = beyond_report.write_report(out, tmp_path / 'paper-logs', workers=2,
                                        report=said.append)
    text = readme.read_text()
    for heading in ('## 1. Evaluations to the first hit', '## 2. Target 6',
                    '## 3. The new strikes', '## 4. Robustness', '## Movement files'):
        assert heading in text
    # The table row of target 3 holds what the logs hold.
    cma, _ = read_run(out / 'logs' / 'cma-es-single-t3-s1.jsonl')
    direct, records = read_run(tmp_path / 'paper-logs' / 'target3.jsonl')
    assert cma.evaluations == 3 and direct.evaluations == len(records) == 4
    row = next(line for line in text.splitlines() if line.startswith('| 3 |'))
    assert f'{cma.best_l_star:.3f}' in row and f'{direct.best_l_star:.3f}' in row
    assert (out / 'first-hits.png').stat().st_size and (out / 'robustness.png').stat().st_size
    # The richer primitives were searched on target 6 and logged with their primitive.
    settings = json.loads((out / 'logs' / 'cma-es-double-t6-s1.jsonl').read_text()
                          .splitlines()[0])['settings']
    assert settings['primitive'] == 'double' and settings['max_evaluations'] == 3
    assert any('searches on 2 workers' in line for line in said)
    # A second run finds every log complete and searches nothing.
    said.clear()
    beyond_report.write_report(out, tmp_path / 'paper-logs', workers=2, report=said.append)
    assert not any('searches on' in line for line in said), said
    assert readme.read_text().split('Regenerated in')[0] == text.split('Regenerated in')[0]
