"""
What every episode path shares: how an episode fails, and what produced its result.

The provenance of an episode result names the plant (the hash of the model it built, the
simulator, its episode settings) and the controller (the hash of its gains and arm model),
each as reported by the side that owns it. A search records it with every evaluation and
refuses to mix evaluations made by different plants or controllers.
"""
import hashlib
import json


class EpisodeFailed(RuntimeError):
    """An episode could not be run to its end: a node missing, slow or failing, a bad command."""


# How the plant's answer begins when its real-time guard stopped an episode.
GUARD_TRIPPED = 'the real-time guard stopped the episode: '


class GuardTripped(EpisodeFailed):
    """A real-time episode the plant's guard stopped: too many missed deadlines in a row."""


# The plant's keys, then the controller's.
PLANT_KEYS = ('simulator', 'model_sha256', 'duration', 'control_period', 'scored_nodes',
              'command_delay_ticks')
CONTROLLER_KEYS = ('controller_sha256',)
PROVENANCE_KEYS = PLANT_KEYS + CONTROLLER_KEYS


def digest(value) -> str:
    """Return a short SHA-256 of a string, or of a JSON-able value (canonical JSON)."""
    text = value if isinstance(value, str) else json.dumps(value, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def difference(expected: dict, found: dict) -> str:
    """'' if the two provenances agree, else what differs, in one line."""
    changed = [f'{key} {expected.get(key)!r} -> {found.get(key)!r}' for key in PROVENANCE_KEYS
               if expected.get(key) != found.get(key)]
    return ', '.join(changed)
