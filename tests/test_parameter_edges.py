"""
Every parameter's range means it: an accepted value runs an episode or refuses it, named.

None divides by zero, hangs, or stops the node.

Each edge of each declared range of the plant and the controller is tried (low, high and,
for a float, the least value above low), and hypothesis draws more from inside the ranges:
a live parameter is set on the running node, an at-configure one through cleanup and
configure, then an episode of Table 1's target 3 movement runs over the nodes.
"""
import math
import re

from helpers import set_parameter
from hypothesis import given, HealthCheck, settings
from hypothesis import strategies as st
from lifecycle_msgs.msg import Transition
import pytest
from whip_common.episodes import EpisodeFailed
from whip_common.movement import Movement
from whip_common.services import call, lifecycle_state
from whip_common.study import TABLE1
from whip_common.targets import target_position
from whip_controller.controller_node import PARAMETERS as CONTROLLER
from whip_optimizer.node_episodes import NodeEpisodes
from whip_sim.plant_node import PARAMETERS as PLANT

PERIOD = 0.001                    # s: the plant's period here, 1 kHz keeps episodes short
DURATION = 0.05                   # s of simulation per episode, unless the duration is tried
ANSWERED_WITHIN = 90.0            # s: an episode at an edge still ends in this
MOVEMENT = Movement.from_params(TABLE1[3])
# Left out: the process set-up (a real-time priority or a CPU needs root and that CPU;
# test_realtime sets them up).
NOT_EPISODE_SHAPING = ('realtime_priority', 'cpu')
# Tried on the wall clock (the episodes here are lockstep unless the plant's factor is).
ON_THE_WALL_CLOCK = {'realtime_factor': 0.0, 'max_consecutive_misses': 1.0,
                     'realtime_spin': 1.0}
# An unexpected exception answered as `episode failed: ZeroDivisionError(...)`.
UNEXPECTED = re.compile(r'\b[A-Z]\w*(Error|Exception)\(')


def node_parameters(output_dir):
    return {'whip_plant': {'control_period': PERIOD}}


def ranged(table, node) -> list:
    return [(node, spec) for spec in table
            if spec.value_range is not None and spec.name not in NOT_EPISODE_SHAPING]


CASES = ranged(PLANT, 'whip_plant') + ranged(CONTROLLER, 'impedance_controller')


def edges_of(spec) -> list:
    """Return a Spec's edges: low, high and, for a float, the least value above low."""
    low, high = spec.value_range
    if isinstance(spec.default_value(), int):
        return [low, high]
    return [float(low), math.nextafter(float(low), math.inf), float(high)]


EDGES = [(node, spec, value) for node, spec in CASES for value in edges_of(spec)]


def values_of(spec):
    """Return hypothesis's values of a Spec: any in its range."""
    low, high = spec.value_range
    if isinstance(spec.default_value(), int):
        return st.integers(low, high)
    return st.floats(float(low), float(high))


@pytest.fixture(scope='module')
def episodes(client):
    return NodeEpisodes(client, duration=DURATION, timeout_s=ANSWERED_WITHIN)


def transition(client, node, transition_id):
    from lifecycle_msgs.srv import ChangeState
    service = client.create_client(ChangeState, f'/{node}/change_state')
    try:
        answer = call(service, ChangeState.Request(transition=Transition(id=transition_id)),
                      30.0)
    finally:
        client.destroy_client(service)
    assert answer.success, (node, transition_id)


def set_at_configure(client, node, name, value) -> bool:
    """Set an at-configure parameter: deactivate, clean up, set, configure, activate."""
    transition(client, node, Transition.TRANSITION_DEACTIVATE)
    transition(client, node, Transition.TRANSITION_CLEANUP)
    accepted = set_parameter(client, node, name, value).successful
    transition(client, node, Transition.TRANSITION_CONFIGURE)
    transition(client, node, Transition.TRANSITION_ACTIVATE)
    return accepted


def tried(episodes) -> str:
    """Run one episode: '' if it ran, else the reason it was refused."""
    try:
        episodes.run(MOVEMENT, target_position(3))
    except EpisodeFailed as failure:
        return str(failure)
    return ''


@pytest.mark.parametrize('node, spec, value', EDGES,
                         ids=[f'{spec.name}={value!r}' for _, spec, value in EDGES])
def test_each_edge_of_each_range_runs_an_episode_or_is_refused_with_a_reason(
        client, episodes, node, spec, value):
    try_value(client, episodes, node, spec, value)


# The same 40 draws each run: with fresh ones a run took 19-96 s (some draw long episodes).
@settings(max_examples=40, deadline=None, database=None, derandomize=True,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_any_value_in_a_range_runs_an_episode_or_is_refused_with_a_reason(
        client, episodes, data):
    node, spec = data.draw(st.sampled_from(CASES), label='parameter')
    try_value(client, episodes, node, spec, data.draw(values_of(spec), label=spec.name))


def try_value(client, episodes, node, spec, value) -> None:
    """Set `value`, run an episode, restore the default: answered, named, the node alive."""
    default = spec.default_value()
    if spec.name == 'episode_duration':
        episodes.duration = 0.0                     # the parameter's, not the request's
    episodes.realtime_factor = ON_THE_WALL_CLOCK.get(spec.name, -1.0)   # 0: the plant's
    try:
        if spec.at_configure:
            accepted = set_at_configure(client, node, spec.name, value)
        else:
            accepted = set_parameter(client, node, spec.name, value).successful
        reason = tried(episodes)
        assert not UNEXPECTED.search(reason), (spec.name, value, reason)
        assert accepted or not reason, (spec.name, value, reason)   # refused: unchanged
    finally:
        episodes.duration, episodes.realtime_factor = DURATION, -1.0
        if spec.at_configure:
            set_at_configure(client, node, spec.name, default)
        else:
            assert set_parameter(client, node, spec.name, default).successful
    for name in ('whip_plant', 'impedance_controller'):
        assert lifecycle_state(client, f'/{name}') == 'active', name
    assert tried(episodes) == '', 'the defaults no longer run an episode'
