"""A repertoire's choice of the next strike, and its file."""
import json

import pytest
from whip_search.repertoire import LIKENESS_M, Repertoire

# Four simulated whips, three candidates (L* in m, 0 a hit): a hits w1 and w2, b hits w3 and
# w4, c hits w4. The strike's L* tells w1 and w2 (near 0.3) from w3 and w4 (near 0.1).
STRIKE = [0.30, 0.32, 0.10, 0.12]
L_STAR = [[0.0, 0.4, 0.4], [0.0, 0.4, 0.2], [0.3, 0.0, 0.2], [0.3, 0.0, 0.0]]


def repertoire(l_star=L_STAR, strike=STRIKE):
    return Repertoire(target=4, primitive='single', strike=[0.0] * 9,
                      whips=[{'label': f'w{k + 1}', 'factors': {}, 'strike_l_star': s}
                             for k, s in enumerate(strike)],
                      candidates=[{'whip': name, 'params': [float(k)] * 9}
                                  for k, name in enumerate('abc')],
                      l_star=l_star)


def test_the_next_candidate_hits_the_whips_most_like_the_real_one():
    r = repertoire()
    assert r.next_candidate(0.31, {}) == 0          # like w1 and w2: a hits both
    assert r.next_candidate(0.11, {}) == 1          # like w3 and w4: b
    assert r.next_candidate(0.31, {0: 0.3}) == 1    # a missed as on w3, w4: b
    assert r.next_candidate(0.11, {1: 0.4}) == 0    # b missed as on w1, w2: a
    assert r.next_candidate(0.11, {0: 0.3, 1: 0.4}) == 2
    assert r.next_candidate(0.11, {0: 0.3, 1: 0.4, 2: 0.1}) is None


def test_with_no_whip_alike_the_candidate_that_hits_most_whips_goes_first():
    r = repertoire(strike=[0.3, 0.3, 0.3, 0.3])
    assert r.next_candidate(0.3 + 40 * LIKENESS_M, {}) == 0    # a and b hit 2 each: the first
    assert r.next_candidate(0.3 + 40 * LIKENESS_M, {0: 9.0}) == 1


def test_leaving_a_whip_out_drops_its_row_and_its_candidate():
    r = repertoire()
    r.candidates[2]['whip'] = 'w4'
    out = r.without('w4')
    assert [w['label'] for w in out.whips] == ['w1', 'w2', 'w3']
    assert [c['whip'] for c in out.candidates] == ['a', 'b']
    assert out.l_star == [[0.0, 0.4], [0.0, 0.4], [0.3, 0.0]]


def test_a_repertoire_file_reads_back_and_a_malformed_one_is_refused(tmp_path):
    path = tmp_path / 'r.json'
    repertoire().write(path)
    assert Repertoire.read(path) == repertoire()
    assert Repertoire.read(path).sha256 == repertoire().sha256
    data = json.loads(path.read_text())
    data['l_star'] = data['l_star'][:2]
    path.write_text(json.dumps(data))
    with pytest.raises(ValueError, match='one row of 3 L'):
        Repertoire.read(path)
    del data['whips'][0]['strike_l_star']
    path.write_text(json.dumps(data))
    with pytest.raises(ValueError, match='malformed'):
        Repertoire.read(path)
    path.write_text('{"target": 4}')
    with pytest.raises(ValueError, match='not a repertoire file'):
        Repertoire.read(path)
