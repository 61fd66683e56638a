"""
Adaptation: a model's strike brought onto a plant whose whip is not the model.

An adaptation is a one-target campaign (campaign.py) from the model's strike: its first
throw is the strike as it is; if that misses, BOBYQA searches about it with small steps
first (LOCAL_STEPS['same target']), then from nothing. With a repertoire (repertoire.py:
strikes adapted in simulation to other whips, and their L* on each other's whips) the
strike is thrown first, then up to REPERTOIRE_TRIES of the candidates most likely to hit
this whip by the throws' L*, then BOBYQA about the best throw, before the searches from
the strike. `whip adapt` and `whip beyond` (section 6) adapt through `adaptation`.
"""
from .campaign import Campaign


def adaptation(*, target: int, strike, episodes, budget: int = None, log_path=None,
               resume: bool = False, repertoire=None) -> Campaign:
    """
    Return the campaign that adapts `strike` (a Movement) to the plant of `episodes`.

    ValueError or LogError if anything is wrong, before anything is thrown.
    """
    return Campaign(targets=[target], episodes=episodes, budget=budget, log_path=log_path,
                    resume=resume, known={target: strike},
                    repertoires={target: repertoire} if repertoire else {})
