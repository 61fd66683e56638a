"""Campaigns (several targets in one run) and adaptation, against their own logs."""
import json
import math
import subprocess
import sys

import pytest
import readme
from whip_common.study import TABLE1
from whip_search.campaign import Campaign, campaign_order, read_campaign
from whip_search.episode import EpisodeRunner
from whip_search.evaluation_log import read_log
from whip_search.repertoire import Repertoire

PERIOD = 1e-3
BUDGET = 45               # seed 1: T1 hits at 40, then 5 throws of T4 from its strike


def same_strike(thrown, strike) -> bool:
    """Whether BOBYQA's first throw is the strike: to an ulp or two (it works in x / dx)."""
    return all(math.isclose(a, b, rel_tol=4 * sys.float_info.epsilon)
               for a, b in zip(thrown, strike, strict=True))


def campaign(log, **options):
    return Campaign(targets=[1, 4], episodes=EpisodeRunner(control_period=PERIOD), seed=1,
                    budget=BUDGET, log_path=log, **options)


@pytest.fixture(scope='module')
def whole(tmp_path_factory):
    log = tmp_path_factory.mktemp('campaign') / 'whole.jsonl'
    return campaign(log).run(), log


def test_a_campaign_on_two_near_targets_is_what_its_log_says(whole):
    result, log = whole
    settings, records = read_log(log)
    assert settings['campaign'] and settings['targets'] == [1, 4] == list(result.per_target)
    assert [r['evaluation'] for r in records] == list(range(1, result.evaluations + 1))
    assert result.evaluations == len(records) <= BUDGET
    targets = [r['target'] for r in records]
    assert targets == sorted(targets, key=[1, 4].index)          # one target after the other
    for target, outcome in result.per_target.items():
        mine = [r for r in records if r['target'] == target]
        assert outcome.evaluations == len(mine)
        best = min(mine, key=lambda r: r['l_star'])
        assert (outcome.l_star, outcome.params, outcome.hit) == \
            (best['l_star'], best['params'], best['hit'])
        hits = [k for k, r in enumerate(mine) if r['hit']]
        assert hits in ([], [len(mine) - 1])                     # a hit ends its phase
    assert records[0]['phase'] == 'global'                       # the first from nothing
    if result.per_target[1].hit:                                 # then from its strike
        later = [r for r in records if r['target'] == 4]
        assert later[0]['phase'] == 'local from T1 step 0.06'
        assert same_strike(later[0]['params'], result.per_target[1].params)
    assert read_campaign(log).as_dict()['per_target'] == result.as_dict()['per_target']
    assert all(r['provenance'] == records[0]['provenance'] for r in records)


def test_an_interrupted_campaign_resumes_to_the_uninterrupted_result(whole, tmp_path):
    result, whole_log = whole
    calls = []
    stopped = campaign(tmp_path / 'stopped.jsonl').run(
        should_stop=lambda: calls.append(1) or len(calls) > 3)
    assert stopped.stopped and 0 < stopped.evaluations < 4
    assert stopped.evaluations == len(read_log(tmp_path / 'stopped.jsonl')[1])
    # Killed after 25 evaluations: the log ends there (its first line is the settings).
    log = tmp_path / 'cut.jsonl'
    log.write_text(''.join(whole_log.read_text().splitlines(keepends=True)[:26]))
    resumed = campaign(log, resume=True).run()
    assert resumed.replayed == 25
    assert resumed.as_dict()['per_target'] == result.as_dict()['per_target']
    assert resumed.evaluations == result.evaluations
    def untimed(path):
        return [{k: v for k, v in r.items() if k != 'wall_s'} for r in read_log(path)[1]]
    assert untimed(log) == untimed(whole_log)


def test_the_order_puts_each_far_target_after_its_near_partner_and_the_seed_permutes():
    orders = {tuple(campaign_order([1, 2, 3, 4, 5, 6], seed)) for seed in range(1, 6)}
    assert len(orders) > 1
    for order in orders:
        for far in (4, 5, 6):
            assert order.index(far) == order.index(far - 3) + 1


def test_readmes_campaign_and_adapt_lines_print_their_json(tmp_path):
    run = subprocess.run(readme.argv('whip campaign --targets 1 2 3 4 5 6 --json',
                                     '--max-evaluations', '6', '--control-period', str(PERIOD),
                                     '--log', str(tmp_path / 'c.jsonl')),
                         capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr
    summary = json.loads(run.stdout.splitlines()[-1])
    assert {'evaluations', 'per_target', 'all_hit', 'order'} <= set(summary)
    assert summary['evaluations'] == 6 and set(summary['per_target']) == set('123456')
    assert sorted(summary['order']) == [1, 2, 3, 4, 5, 6]
    assert {'evaluations', 'hit', 'params'} <= set(summary['per_target']['1'])
    movement = tmp_path / 'strike.json'
    movement.write_text(json.dumps({'initial': TABLE1[3][:4], 'final': TABLE1[3][4:8],
                                    'duration': TABLE1[3][8]}))
    (tmp_path / 'whip.json').write_text('{"link_length": 0.074}')
    run = subprocess.run(readme.argv('whip adapt --target 3 --movement FILE --whip whip.json',
                                     '--max-evaluations', '2', '--control-period', str(PERIOD),
                                     '--log', str(tmp_path / 'a.jsonl'), '--json',
                                     replace={'FILE': str(movement)}),
                         cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr
    adapted = json.loads(run.stdout.splitlines()[-1])
    assert adapted['target'] == 3 and 1 <= adapted['evaluations'] <= 2
    first = json.loads((tmp_path / 'a.jsonl').read_text().splitlines()[1])
    assert first['phase'] == 'local from T3 step 0.02'
    assert same_strike(first['params'], TABLE1[3])


def test_whip_adapt_throws_the_repertoire_s_candidates_in_its_order(tmp_path):
    """The strike, then the candidate that hits the simulated whips most like the real one."""
    strike, far, near = TABLE1[1], TABLE1[2], TABLE1[3]   # T1's strike misses target 3
    movement = tmp_path / 'strike.json'
    movement.write_text(json.dumps({'initial': strike[:4], 'final': strike[4:8],
                                    'duration': strike[8]}))
    repertoire = Repertoire(3, 'single', list(strike),
                            [{'label': 'w1', 'factors': {}, 'strike_l_star': 0.5}],
                            [{'whip': 'far', 'params': list(far)},
                             {'whip': 'near', 'params': list(near)}], [[0.3, 0.0]])
    repertoire.write(tmp_path / 'r.json')
    log = tmp_path / 'a.jsonl'
    run = subprocess.run(['whip', 'adapt', '--target', '3', '--movement', str(movement),
                          '--repertoire', str(tmp_path / 'r.json'), '--max-evaluations', '4',
                          '--control-period', str(PERIOD), '--log', str(log), '--json'],
                         capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr
    settings, records = read_log(log)
    assert settings['repertoires'] == {'3': repertoire.sha256}
    assert [(r['phase'], r['params']) for r in records[:2]] == [
        ('strike', list(strike)), ('repertoire: near', list(near))]
    assert not records[0]['hit']
    if not records[1]['hit']:                       # then the other, then about the best
        assert (records[2]['phase'], records[2]['params']) == ('repertoire: far', list(far))
        best = min(records[:3], key=lambda r: r['l_star'])
        assert records[3]['phase'] == 'local from the best throw step 0.02'
        assert same_strike(records[3]['params'], best['params'])
    repertoire.strike = list(far)                         # built from another strike
    repertoire.write(tmp_path / 'other.json')
    refused = subprocess.run(['whip', 'adapt', '--target', '3', '--movement', str(movement),
                              '--repertoire', str(tmp_path / 'other.json')],
                             capture_output=True, text=True, timeout=60)
    assert refused.returncode != 0 and refused.stderr.count('\n') == 1
    assert refused.stderr.startswith('whip adapt: the repertoire for target 3 was built from '
                                     'another strike'), refused.stderr
