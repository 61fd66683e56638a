"""
A repertoire: strikes adapted in simulation to whips unlike the model, tried in turn.

Before a robot throws, its model can be varied at no cost: strikes adapted to many
simulated whips (their mass, length, stiffness and damping off the model's), and the L*
each of them and the model's strike score on each of those whips, are known beforehand.
On the real whip, each throw's L* says which simulated whips it resembles: a whip whose
L*s for the throws made so far lie near the real ones (a Gaussian likeness, LIKENESS_M
wide) weighs more. The next throw is the untried candidate that hits the most weight;
ties go to the candidate that hits most whips in all. This is trial-and-error learning
with a prior from simulation (Cully et al., Nature 2015), the throws' L* as its evidence.

A repertoire file is one JSON object: `repertoire` (the format, 1), `target`, `primitive`,
`strike` (the model's strike the candidates were adapted from), `whips` (the simulated
whips the strike misses: `label`, `factors`, `strike_l_star`), `candidates` (each a `whip`
label and the `params` adapted to it) and `l_star` (per whip, per candidate: the L* that
candidate scores on that whip, 0 for a hit).
"""
from dataclasses import dataclass
import json
import math

from whip_common.episodes import digest
from whip_common.output import open_file

REPERTOIRE_FORMAT = 1
LIKENESS_M = 0.05       # L*s this far apart (m) make two whips seem alike by exp(-1/2)


@dataclass
class Repertoire:
    """Candidate strikes for one target and the L* each scores on each simulated whip."""

    target: int
    primitive: str
    strike: list            # the model's strike (params) the candidates were adapted from
    whips: list             # [{'label', 'factors', 'strike_l_star'}]: whips the strike misses
    candidates: list        # [{'whip', 'params'}]
    l_star: list            # l_star[whip][candidate] (m), 0 for a hit

    def __post_init__(self):
        width = len(self.candidates)
        if len(self.l_star) != len(self.whips) or any(len(row) != width for row in self.l_star):
            raise ValueError(f'a repertoire needs one row of {width} L* per whip '
                             f'({len(self.whips)} whips, {len(self.l_star)} rows)')

    def next_candidate(self, strike_l_star: float, thrown: dict):
        """
        Index of the candidate to throw next, or None when every candidate has been thrown.

        `strike_l_star`: the strike's L* on the real whip; `thrown`: {candidate index: its
        L* there} of the candidates thrown so far (all misses).
        """
        left = [j for j in range(len(self.candidates)) if j not in thrown]
        if not left:
            return None
        weights = []
        for whip, row in zip(self.whips, self.l_star):
            misfit = (whip['strike_l_star'] - strike_l_star) ** 2 + sum(
                (row[j] - value) ** 2 for j, value in thrown.items())
            weights.append(math.exp(-misfit / (2 * LIKENESS_M ** 2)))

        def score(j):
            hits = [row[j] == 0.0 for row in self.l_star]
            return (sum(w for w, hit in zip(weights, hits) if hit), sum(hits), -j)
        return max(left, key=score)

    def check_for(self, target: int, strike, family: str) -> None:
        """Raise ValueError unless built for this target, strike (vector) and primitive."""
        if strike is None:
            raise ValueError(f'a repertoire for target {target} needs its known strike')
        if self.target != target or self.primitive != family:
            raise ValueError(f'the repertoire is for target {self.target} ({self.primitive}), '
                             f'not target {target} ({family})')
        if len(self.strike) != len(strike) or \
                any(abs(a - b) > 1e-9 for a, b in zip(self.strike, strike)):
            raise ValueError(f'the repertoire for target {target} was built from another '
                             'strike than the movement given')

    @property
    def sha256(self) -> str:
        """Return a digest of the repertoire's content (a campaign log's settings name it)."""
        return digest(self.as_dict())

    def without(self, label: str) -> 'Repertoire':
        """Return the repertoire without a whip and its candidate (a leave-one-out study)."""
        rows = [i for i, whip in enumerate(self.whips) if whip['label'] != label]
        columns = [j for j, c in enumerate(self.candidates) if c['whip'] != label]
        return Repertoire(self.target, self.primitive, self.strike,
                          [self.whips[i] for i in rows],
                          [self.candidates[j] for j in columns],
                          [[self.l_star[i][j] for j in columns] for i in rows])

    def as_dict(self) -> dict:
        """Return the file's JSON object."""
        return {'repertoire': REPERTOIRE_FORMAT, 'target': self.target,
                'primitive': self.primitive, 'strike': list(self.strike),
                'whips': self.whips, 'candidates': self.candidates, 'l_star': self.l_star}

    def write(self, path) -> None:
        """Write the repertoire file."""
        with open_file(path, 'w') as out:
            out.write(json.dumps(self.as_dict(), indent=1) + '\n')

    @classmethod
    def read(cls, path) -> 'Repertoire':
        """Read a repertoire file (ValueError with the reason if it is not one)."""
        try:
            with open_file(path) as stream:
                data = json.loads(stream.read())
        except (OSError, json.JSONDecodeError) as error:
            raise ValueError(f'cannot read the repertoire {path}: {error}') from None
        return cls.from_dict(data, str(path))

    @classmethod
    def from_dict(cls, data, name: str = 'a repertoire') -> 'Repertoire':
        """Return the repertoire of a file's JSON object (ValueError if it is not one)."""
        if not isinstance(data, dict) or data.get('repertoire') != REPERTOIRE_FORMAT:
            raise ValueError(f'{name} is not a repertoire file (format {REPERTOIRE_FORMAT})')
        try:
            return cls(int(data['target']), str(data['primitive']),
                       [float(v) for v in data['strike']],
                       [{'label': w['label'], 'factors': dict(w['factors']),
                         'strike_l_star': float(w['strike_l_star'])} for w in data['whips']],
                       [{'whip': c['whip'], 'params': [float(v) for v in c['params']]}
                        for c in data['candidates']],
                       [[float(v) for v in row] for row in data['l_star']])
        except (KeyError, TypeError, ValueError) as error:
            raise ValueError(f'{name}: a malformed repertoire ({error})') from None
