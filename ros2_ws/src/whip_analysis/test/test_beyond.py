"""`whip beyond` end to end on a small plan: searches, report, reuse of its logs."""
import math

import pytest
from whip_analysis import beyond, beyond_campaign, beyond_report, strike_cases
from whip_analysis.beyond import read_run
from whip_analysis.beyond_adaptation import adaptation_cases, adaptation_verdict
from whip_common.targets import target_position
from whip_search.campaign import read_campaign
from whip_search.evaluation_log import log_file, logs_in, read_log
from whip_search.repertoire import Repertoire
from whip_sim.model import ModelParams


@pytest.fixture
def small_study(monkeypatch):
    """Return the study's plan cut to target 3, one seed and a few evaluations a search."""
    for name, value in (('TARGETS', (3,)), ('SEEDS', (1,)), ('PRIMITIVE_SEEDS', (1,)),
                        ('BUDGET', 3), ('EARLY_BUDGET', 2), ('CAMPAIGN_BUDGET', 3),
                        ('ADAPTATION_BUDGET', 2),
                        ('DIRECT_L_BUDGET', 4), ('JOINT_MODELS', 2), ('ROBUST_MODELS', 2),
                        ('ROBUST_BUDGET', 2), ('ONE_AT_A_TIME', (1.2,)),
                        ('RICHER_PRIMITIVES', ('double',))):
        monkeypatch.setattr(beyond, name, value)
    # The strike studies: target 3 on the model, from a reference of 4 movements; the
    # second study drawn, so that its two lockstep columns run.
    for name, value in (('STUDY_TARGETS', (3,)), ('JUDGED_INSIDE', 0), ('JUDGED_EDGE', 0),
                        ('JUDGED_WHIPS', 0), ('REFERENCE_MOVEMENTS', 4),
                        ('STUDY2_TARGET_SEED', 1), ('STUDY2_WHIP_SEED', 1),
                        ('STUDY2_INSIDE', 0), ('STUDY2_EDGE', 0), ('STUDY2_WHIPS', 0)):
        monkeypatch.setattr(strike_cases, name, value)


def test_beyond_searches_reports_and_then_reuses_its_logs(small_study, tmp_path):
    said = []
    out = tmp_path / 'beyond'
    readme = beyond_report.write_report(out, tmp_path / 'paper-logs', workers=2,
                                        report=said.append)
    text = readme.read_text()
    for heading in ('## 1. Evaluations to the first hit', '## 2. Target 6', '## 3. Campaigns',
                    '## 4. The new strikes', '## 5. Robustness', '## 6. Adaptation',
                    '### With a repertoire from simulation', '## Movement files',
                    '## Whip files', '## Repertoire files', '## Strike any point',
                    '## Atlas files', '## Strike logs'):
        assert heading in text
    # The table row of target 3 holds what the logs hold.
    cma, _ = read_run(out / 'logs' / 'cma-es-single-t3-s1.jsonl')
    direct, records = read_run(tmp_path / 'paper-logs' / 'target3.jsonl')
    assert cma.evaluations == 3 and direct.evaluations == len(records) == 4
    row = next(line for line in text.splitlines() if line.startswith('| 3 |'))
    hits = f'{int(cma.first_hit > 0)}/1'
    assert row.count(hits) >= 1, row
    campaign = read_campaign(out / 'logs' / 'campaign-s1.jsonl')
    assert campaign.evaluations == 3
    row = next(line for line in text.splitlines() if line.startswith('| campaign | 1 |'))
    assert f'| {campaign.evaluations} |' in row
    assert (out / 'first-hits.png').stat().st_size and (out / 'robustness.png').stat().st_size
    # The richer primitives were searched on target 6 and logged with their primitive.
    settings, _ = read_log(out / 'logs' / 'cma-es-double-t6-s1.jsonl')
    assert settings['primitive'] == 'double' and settings['max_evaluations'] == 3
    assert any('searches on 2 workers' in line for line in said)
    # The reach limit, from the model's lengths: the whip must span the far targets'
    # distance less a hit's distance and the arm.
    model = ModelParams()
    arm = model.arm.upper_arm_length + model.arm.forearm_length
    whip = model.whip.nodes * model.whip.link_length
    far = math.dist((0, 0, 0), target_position(4))
    limit = (far - model.target_radius - model.whip.node_radius - arm) / whip
    assert f"links shorter than {limit:.4f} of the model's cannot reach them" in text
    # The repertoire of target 3, and an adaptation with it per whip that can reach it.
    repertoire = Repertoire.read(out / 'repertoire-t3.json')
    assert repertoire.target == 3 and len(repertoire.l_star) == len(repertoire.whips)
    reachable = [label for t, label, _ in adaptation_cases() if t == 3]
    assert [p.name for p in logs_in(out / 'logs', 'adapt-rep-t3-*')] == sorted(
        f'adapt-rep-t3-{label.replace(" ", "-")}.jsonl' for label in reachable)
    # Finished, every log is kept gzipped.
    assert not list((out / 'logs').rglob('*.jsonl')) and list((out / 'logs').rglob('*.gz'))
    # Written again from the logs alone: the same report, and not a log changed.
    logs = {p: p.read_bytes() for p in sorted((out / 'logs').rglob('*')) if p.is_file()}
    said.clear()
    beyond_report.write_report(out, tmp_path / 'paper-logs', report=said.append,
                               report_only=True)
    assert not any('searches on' in line for line in said), said
    assert readme.read_text() == text
    assert {p: p.read_bytes() for p in sorted((out / 'logs').rglob('*'))
            if p.is_file()} == logs
    # The second strike study ran target 3 on the model in both lockstep columns.
    assert [len(logs_in(out / 'logs' / d, 'model-*')) for d in ('strike2', 'strike2-mocap')] \
        == [1, 1]
    assert '### The second study: as a robot would throw and see' in text
    # A strike case not finished is counted apart, not run.
    for log in logs_in(out / 'logs' / 'strike2', 'model-*'):
        log_file(log).unlink()
    text = beyond_report.write_report(out, tmp_path / 'paper-logs', report=said.append,
                                      report_only=True).read_text()
    assert '**The study is not finished**: cases still to come, ideal sensing, lockstep 1;' \
        in text
    assert not logs_in(out / 'logs' / 'strike2', 'model-*')


def test_the_verdicts_follow_the_rows_they_judge():
    from whip_analysis.paper_report import table2_verdict
    from whip_common.study import TABLE1  # noqa: F401  (the rows below are made up)
    assert 'met' in beyond_campaign.campaign_verdict([(350, True), (420, True), (380, True)])
    assert '(met; the mark not met)' in beyond_campaign.campaign_verdict([(350, True)] * 3)
    assert '(met; the mark met)' in beyond_campaign.campaign_verdict([(250, True)] * 3)
    assert '(not met; the mark not met)' in beyond_campaign.campaign_verdict(
        [(700, True), (800, True), (350, True)])
    assert '2/3 seeds (not met)' in beyond_campaign.campaign_verdict(
        [(350, True), (420, False), (380, True)])
    assert 'median 8 (met), 100% within 30 (met)' in adaptation_verdict(
        [8, 5, 12], 50)
    assert '(not met)' in adaptation_verdict([8, 0, 40], 50)
    good = [(1, 0.012, (-0.002, -0.976, 0.220), 1.0)]
    assert table2_verdict(good).startswith('1 of 1 rows match')
    bad = [(1, 0.030, (-0.002, -0.976, 0.220), 40.0)]
    assert '0 of 1 rows match' in table2_verdict(bad) and 'normal by 40 deg' in table2_verdict(bad)
