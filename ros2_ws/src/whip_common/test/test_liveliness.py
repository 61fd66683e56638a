"""
Lifelines without ROS: liveliness events and announcements as Fast DDS 2.14 delivered them.

Each sequence is (time, what) where what is ('event', alive_change, not_alive_change,
publishers in the graph) or ('announce', process); the recorded ones come from watches of a
plant killed with SIGKILL and restarted (times in s from the watch's start).
"""
import pytest
from whip_common.liveliness import CONFIRM_S, LEASE_S, Lifelines, SHARED_CONFIRM_S

PEER = 'whip_plant'


def feed(lifelines, now, what, *values):
    """Give `lifelines` one step of a sequence."""
    if what == 'event':
        lifelines.writer_changed(PEER, *values, now)
    else:
        lifelines.announced(PEER, values[0], now)


def replay(sequence, until):
    """Feed `sequence` to new Lifelines; return them and their deaths at `until`."""
    lifelines = Lifelines([PEER])
    for step in sequence:
        feed(lifelines, *step)
    return lifelines, lifelines.deaths(until)[PEER]


def test_a_killed_node_is_dead_once_its_lapse_has_lasted_the_confirmation():
    sequence = [(0.0, 'event', 1, 0, 1), (0.0, 'announce', 'A'), (5.0, 'event', -1, 1, 1)]
    assert replay(sequence, 5.0 + CONFIRM_S * 0.99)[1] == 0
    lifelines, deaths = replay(sequence, 5.0 + CONFIRM_S)
    assert deaths == 1 and not lifelines.alive(PEER)


def test_a_live_node_that_lapses_for_a_moment_is_not_dead():
    sequence = [(0.0, 'announce', 'A'), (5.0, 'event', -1, 1, 1), (5.9, 'event', 1, -1, 1)]
    lifelines, deaths = replay(sequence, 60.0)
    assert deaths == 0 and lifelines.alive(PEER)


def test_a_lingering_dead_writer_leaving_the_graph_does_not_revive_a_new_lapse():
    # A kill 13 s after the previous one: the earlier process's participant ends 0.8 s into
    # the new lapse, reported as a lapsed writer lost (the system missed this death for 20 s).
    sequence = [(0.0, 'announce', 'B'), (0.748, 'event', 0, 1, 2), (1.545, 'event', 0, -1, 1)]
    assert replay(sequence, 0.748 + CONFIRM_S)[1] == 1


@pytest.mark.parametrize('removal', [(-1, 0), (0, -1)])
def test_a_lingering_writer_leaving_either_way_is_no_death(removal):
    sequence = [(0.0, 'announce', 'B'), (6.0, 'event', *removal, 1)]
    lifelines, deaths = replay(sequence, 60.0)
    assert deaths == 0 and lifelines.alive(PEER)


def test_the_last_writer_leaving_is_a_stop():
    sequence = [(0.0, 'announce', 'A'), (3.0, 'event', -1, 0, 0)]
    assert replay(sequence, 3.0 + CONFIRM_S)[1] == 1


def test_a_respawn_faster_than_the_lease_is_one_death_whatever_comes_first():
    new_writer_first = [(0.0, 'announce', 'A'), (2.0, 'event', 1, 0, 2),
                        (2.1, 'announce', 'B'), (2.1 + LEASE_S * 0.9, 'event', -1, 1, 2)]
    announcement_first = [(0.0, 'announce', 'A'), (2.0, 'announce', 'B'),
                          (2.0 + LEASE_S * 0.9, 'event', -1, 1, 2)]
    for sequence in (new_writer_first, announcement_first):
        lifelines, deaths = replay(sequence, 60.0)
        assert deaths == 1 and lifelines.alive(PEER), sequence


def test_a_new_writer_while_the_old_stays_lapsed_is_a_respawn():
    sequence = [(0.0, 'announce', 'A'), (3.0, 'event', -1, 1, 1), (3.5, 'event', 1, 0, 2),
                (3.6, 'announce', 'B')]
    lifelines, deaths = replay(sequence, 60.0)
    assert deaths == 1 and lifelines.alive(PEER)


def test_a_lapse_right_after_the_first_sighting_is_the_nodes_own():
    sequence = [(10.0, 'announce', 'A'), (10.2, 'event', -1, 1, 1)]
    assert replay(sequence, 10.2 + CONFIRM_S)[1] == 1


RECORDED = {
    # A watch made before the first kill: counts stay consistent until a lingering writer's
    # removal comes as an alive writer lost (26.549), then below zero.
    'w0': [(4.864, 'event', 1, 0, 1), (4.864, 'announce', 'A'), (7.517, 'event', -1, 1, 1),
           (10.516, 'event', 1, 0, 2), (10.597, 'announce', 'B'), (19.968, 'event', -1, 1, 2),
           (22.521, 'event', 1, 0, 3), (22.603, 'announce', 'C'), (26.549, 'event', -1, 0, 2),
           (32.232, 'event', -1, 1, 2), (34.604, 'event', 1, 0, 3), (34.605, 'announce', 'D'),
           (38.998, 'event', -1, 0, 2), (51.266, 'event', -1, 0, 1)],
    # Made while a killed process lingered: no event for the live writer (Fast DDS's count
    # -1 at its lapse), the lingering one's removal as a lapsed writer lost.
    'w2': [(25.385, 'announce', 'C'), (26.550, 'event', 0, -1, 2), (32.233, 'event', -1, 1, 2),
           (34.605, 'event', 1, 0, 3), (34.606, 'announce', 'D'), (38.999, 'event', 0, -1, 2),
           (51.267, 'event', 0, -1, 1)],
}


@pytest.mark.parametrize('watch, deaths', [('w0', 3), ('w2', 1)])
def test_recorded_kills_and_restarts_count_each_death_once(watch, deaths):
    lifelines = Lifelines([PEER])
    counted = []
    for step in RECORDED[watch]:
        counted.append(lifelines.deaths(step[0])[PEER])
        feed(lifelines, *step)
    assert lifelines.deaths(60.0)[PEER] == deaths and lifelines.alive(PEER)
    assert counted == sorted(counted)


def test_changes_report_each_death_and_return():
    lifelines = Lifelines([PEER])
    lifelines.announced(PEER, 'A', 0.0)
    assert lifelines.changes(0.0) == []                   # a first sighting is no return
    lifelines.writer_changed(PEER, -1, 1, 1, 1.0)
    assert lifelines.changes(1.5) == []                   # lapsed, not yet confirmed
    assert lifelines.changes(1.0 + CONFIRM_S) == [(PEER, False)]
    lifelines.writer_changed(PEER, 1, 0, 2, 4.0)
    lifelines.announced(PEER, 'B', 4.1)
    assert lifelines.changes(5.0) == [(PEER, True)]


def shared_lapse(returned_at=None):
    """Lifelines of two peers lapsing together; the second back at `returned_at`, if given."""
    lifelines = Lifelines(['whip_plant', 'whip_optimizer'])
    for name in ('whip_plant', 'whip_optimizer'):
        lifelines.announced(name, name, 0.0)
    lifelines.writer_changed('whip_plant', -1, 1, 1, 5.0)
    lifelines.writer_changed('whip_optimizer', -1, 1, 1, 5.1)
    if returned_at is not None:
        lifelines.writer_changed('whip_optimizer', 1, -1, 1, returned_at)
    return lifelines


def test_peers_lapsing_together_are_a_stall_until_one_comes_back():
    # A node killed holding a shared-memory port's lock stalls every sender: live peers lapse
    # with it. The one still lapsed when the others are back is the dead one.
    assert shared_lapse().deaths(5.1 + CONFIRM_S * 1.5) == {'whip_plant': 0,
                                                            'whip_optimizer': 0}
    back = shared_lapse(returned_at=5.1 + CONFIRM_S * 1.5)
    assert back.deaths(5.1 + CONFIRM_S * 1.5) == {'whip_plant': 1, 'whip_optimizer': 0}
    assert back.alive('whip_optimizer') and not back.alive('whip_plant')


def test_peers_that_stay_lapsed_together_are_dead_after_the_shared_confirmation():
    lifelines = shared_lapse()
    assert lifelines.deaths(5.1 + SHARED_CONFIRM_S * 0.99) == {'whip_plant': 1,
                                                               'whip_optimizer': 0}
    assert lifelines.deaths(5.1 + SHARED_CONFIRM_S) == {'whip_plant': 1, 'whip_optimizer': 1}
