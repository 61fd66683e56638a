"""
Property-based fuzzing of every service request and the action goal (hypothesis).

The rule: a clear refusal (success false, a one-line reason) or a correct result, and the
node keeps serving.
"""
from hypothesis import given, HealthCheck, settings
from hypothesis import strategies as st
import pytest
from whip_common.movement import Movement
from whip_common.movement_message import from_message
from whip_common.services import call, ServiceFailed
from whip_common.study import TABLE1
from whip_common.system_key import sign_movement, system_key
from whip_common.targets import target_position
from whip_msgs.action import Optimise as OptimiseAction
from whip_msgs.msg import Movement as MovementMsg
from whip_msgs.srv import Optimise, RunEpisode, SetMovement
from whip_optimizer.node_episodes import NodeEpisodes
from whip_tools.ros_client import OptimiseGoal

FUZZ = settings(max_examples=30, deadline=None, derandomize=True,
                suppress_health_check=[HealthCheck.function_scoped_fixture,
                                       HealthCheck.too_slow])
floats = st.one_of(st.floats(allow_nan=True, allow_infinity=True, width=64),
                   st.floats(-4.0, 4.0), st.sampled_from([0.0, -0.0, 1e308, -1e-300]))
arrays = st.lists(floats, min_size=0, max_size=6)
postures = st.one_of(arrays, st.lists(st.floats(-1.5, 1.5), min_size=4, max_size=4))
names = st.one_of(st.text(max_size=12), st.sampled_from(['', 'ok-name', '../up', 'a\n',
                                                         'x.jsonl', 'bag.1']))
periods = st.one_of(floats, st.sampled_from([0.0, 1e-3, 2e-3, 1.5e-4, 1e-5]))


@pytest.fixture(scope='module')
def services(client):
    return {'set_movement': client.create_client(SetMovement,
                                                 '/impedance_controller/set_movement'),
            'run_episode': client.create_client(RunEpisode, '/whip_plant/run_episode'),
            'optimise': client.create_client(Optimise, '/optimise')}


def movement_message(initial, final, duration) -> MovementMsg:
    return MovementMsg(initial=initial, final=final, duration=duration)


def assert_clear(answer):
    assert answer.success or (answer.message and '\n' not in answer.message), answer.message


def still_serving(client):
    """Return a correct episode still runs through both nodes."""
    episodes = NodeEpisodes(client, control_period=1e-3)
    assert episodes.run(Movement.from_params(TABLE1[3]), target_position(3)).hit


@FUZZ
@given(initial=postures, final=postures, duration=floats)
def test_set_movement(services, initial, final, duration):
    message = movement_message(initial, final, duration)
    valid = len(initial) == len(final) == 4 and all(
        v == v and abs(v) != float('inf') for v in [*initial, *final, duration]) \
        and 0 < duration <= 60
    request = SetMovement.Request(movement=message)
    if valid:       # signed as the system's own client signs it; unsigned, it is refused
        unsigned = call(services['set_movement'], request, 30.0)
        assert not unsigned.success and 'not signed' in unsigned.message, unsigned.message
        request.stamp_ns, signature = sign_movement(system_key(), from_message(message))
        request.signature = list(signature)
    answer = call(services['set_movement'], request, 30.0)
    assert_clear(answer)
    assert answer.success == valid, (answer.message, initial, final, duration)


@FUZZ
@given(initial=postures, final=postures, duration=floats, target=arrays,
       episode=st.one_of(floats, st.sampled_from([0.0, 0.01, 0.05])), period=periods)
def test_run_episode(services, initial, final, duration, target, episode, period):
    request = RunEpisode.Request(movement=movement_message(initial, final, duration),
                                 target=target, duration=episode, control_period=period)
    answer = call(services['run_episode'], request, 60.0)
    assert_clear(answer)
    if answer.success:      # only the controller's own movement can run: a fuzzed one never
        assert answer.result.steps > 0


def test_services_keep_serving_after_fuzzing(client, services):
    still_serving(client)


optimise_fields = dict(
    target=st.integers(0, 255), target_xyz=arrays,
    max_evaluations=st.sampled_from([1, 2, 100_001, 2**32 - 1]),
    backend=st.sampled_from(['', 'nodes', 'inprocess', 'gpu', 'nodes\n']),
    control_period=st.one_of(st.sampled_from([1e-3, 2e-3]), periods),
    record=st.sampled_from(['', 'best', 'all', 'none', 'x']), bag_name=names,
    log_name=names, resume=st.booleans())


@FUZZ
@given(**optimise_fields)
def test_optimise_service(services, **fields):
    if fields['control_period'] == 0.0:
        fields['control_period'] = 1e-3        # 0 means the plant's 0.1 ms: slow, not bad
    answer = call(services['optimise'], Optimise.Request(**fields), 120.0)
    assert_clear(answer)
    if answer.success:
        assert answer.evaluations == fields['max_evaluations'] or answer.hit


@settings(FUZZ, max_examples=15)
@given(**optimise_fields)
def test_optimise_action_goal(client, **fields):
    if fields['control_period'] == 0.0:
        fields['control_period'] = 1e-3
    goal = OptimiseGoal(client, OptimiseAction.Goal(**fields))
    try:
        result = goal.run(120.0)
    except ServiceFailed as error:             # refused at once (one search at a time)
        pytest.fail(f'a lone goal was refused: {error}')
    finally:
        goal.destroy()
    assert_clear(result)
    assert goal.status == ('succeeded' if result.success else 'aborted'), result.message


def test_the_optimiser_keeps_serving_after_fuzzing(client):
    goal = OptimiseGoal(client, OptimiseAction.Goal(target=3, max_evaluations=1,
                                                    control_period=1e-3))
    assert goal.run(60.0).evaluations == 1 and goal.status == 'succeeded'
    goal.destroy()
    still_serving(client)
