"""
A hostile peer on the domain can neither stop the system nor change a result.

The peer (tests/hostile_peer.py) is a process of its own: what it sends is dropped, or
fails the episode naming it.
"""
from helpers import outcome, Peer
import pytest
from whip_common.episodes import EpisodeFailed
from whip_common.lockstep import wait_until
from whip_common.movement import Movement
from whip_common.study import TABLE1
from whip_common.targets import target_position
from whip_search.episode import EpisodeRunner

PERIOD = 0.001
MOVEMENT = Movement.from_params(TABLE1[3])
TARGET = target_position(3)


def node_parameters(output_dir):
    return {'whip_plant': {'control_period': PERIOD, 'command_timeout': 2.0}}


@pytest.fixture(scope='module')
def in_process():
    return outcome(EpisodeRunner(control_period=PERIOD).run(MOVEMENT, TARGET))


def same(result, expected) -> bool:
    return outcome(result) == expected


def test_malformed_joint_states_leave_the_controller_answering(nodes, episodes, in_process):
    with Peer('bad-states', '--count', '2000', '--seconds', '30') as peer:
        assert peer.finish() == 2000
    assert 'impedance_controller' not in nodes.dead()
    assert same(episodes.run(MOVEMENT, TARGET), in_process)


@pytest.mark.parametrize('mode, topic, written', [
    ('forged-commands', 'torque commands', '/torque_command'),
    ('future-states', 'joint_states', '/joint_states')])
def test_a_foreign_writer_fails_the_episode_naming_it(nodes, client, episodes, in_process,
                                                      mode, topic, written):
    with Peer(mode, '--movement-id', str(MOVEMENT.movement_id), '--seconds', '12') as peer:
        # Once the plant's graph shows the writer, it must see it at the first tick. The
        # client's graph may show it first, and on a loaded machine by several episodes:
        # an episode before the plant's does changes nothing (a writer not yet seen), and
        # one while the peer writes must fail.
        assert wait_until(lambda: 'hostile_peer' in writers(client, written), 10.0)
        failure = None
        while peer.process.poll() is None:
            try:
                assert same(episodes.run(MOVEMENT, TARGET), in_process)
            except EpisodeFailed as error:
                failure = error
                break
        assert peer.finish() > 0
    assert failure is not None and 'hostile_peer' in str(failure) and topic in str(failure)
    assert same(episodes.run(MOVEMENT, TARGET), in_process)      # once the writer is gone


def test_a_writer_not_yet_seen_changes_no_result(nodes, episodes, in_process):
    """Answers to joint states the plant never sent are dropped, counted, whatever the graph."""
    with Peer('future-states', '--seconds', '6') as peer:
        try:
            result = episodes.run(MOVEMENT, TARGET)
            assert same(result, in_process)
        except EpisodeFailed as failure:
            assert 'hostile_peer' in str(failure)
        assert peer.finish() > 0


def writers(client, topic) -> list:
    return [i.node_name for i in client.get_publishers_info_by_topic(topic)]


def test_a_fuzz_of_every_topic_changes_no_result(nodes, episodes, in_process):
    outcomes, dropped, failed = [], 0, 0
    with Peer('fuzz', '--movement-id', str(MOVEMENT.movement_id), '--count', '4400',
              '--rate', '800', '--seconds', '120') as peer:
        while peer.process.poll() is None and len(outcomes) < 6:
            try:
                result = episodes.run(MOVEMENT, TARGET)
                outcomes.append(same(result, in_process))
                dropped += result.dropped_messages
            except EpisodeFailed as failure:
                outcomes.append('hostile_peer' in str(failure) or str(failure))
                failed += 1
        assert peer.finish() == 4400          # 1,100 a topic
    assert outcomes and all(o is True for o in outcomes), outcomes
    print(f'fuzz: 4400 messages (1,100 a topic) during {len(outcomes)} episodes: '
          f'{len(outcomes) - failed} identical to in-process ({dropped} commands dropped by '
          f'the plant), {failed} failed naming hostile_peer')
    for name in ('whip_plant', 'impedance_controller', 'whip_optimizer'):
        assert name not in nodes.dead(), name
    assert same(episodes.run(MOVEMENT, TARGET), in_process)
