"""
The motion capture stand-in over the real nodes: what a strike sees when a mocap is up.

`whip up --mocap`'s four processes (the plant publishing whip_state at the stand-in's feed
rate, only at its camera's instants): the markers on `mocap/markers` are PointCloud2 as a
lab's driver publishes them, and a strike over the nodes, seeing the throws through them
and fitting the whip to them, throws and logs exactly what the in-process strike seeing
the in-process plant through the same model throws and logs (lockstep, the same seed).
"""

import os

from helpers import one_movement_atlas, set_parameter, strike_over_the_nodes, untimed
import numpy as np
import pytest
from sensor_msgs.msg import PointCloud2
from whip_common.lockstep import wait_until
from whip_common.movement import Movement
from whip_common.study import TABLE1
from whip_common.targets import target_position
from whip_common.timing import to_nanoseconds
from whip_mocap.capture import CaptureSettings, frame_stamps
from whip_msgs.msg import WhipState
from whip_search.evaluation_log import read_log
from whip_strike.simulator import SimulatedPlant, whip_of
from whip_strike.strike import Strike
from whip_tools.launcher import MOCAP, NODES
from whip_tools.launcher import node_parameters as setup_of

PERIOD = 0.001            # s: 1 kHz keeps the episodes short
FEED_NS = 1_000_000       # ns between the states of the stand-in's 1 kHz stream
DURATION = 1.2            # s: Table 1's target 3 strike passes its target before
FACTORS = {'link_length': 1.04, 'node_mass': 1.1}    # the plant's whip, not the model
TARGET = (1.05, 0.92, 1.42)
ATLAS = 'tiny-atlas.npz'
STARTED_NODES = NODES + (MOCAP,)


def node_parameters(output_dir):
    parameters = setup_of(control_period=PERIOD, whip=whip_of(FACTORS), mocap=True)
    parameters['whip_plant']['episode_duration'] = DURATION
    return parameters


@pytest.fixture(scope='module')
def atlas(output_dir):
    """Return an atlas of one movement (Table 1's target 3), in the optimiser's output_dir."""
    return one_movement_atlas(output_dir / ATLAS, PERIOD, DURATION)



def test_the_markers_are_point_clouds_of_the_marker_nodes(nodes, client):
    clouds, states = [], []
    client.create_subscription(PointCloud2, '/mocap/markers', clouds.append, 1000)
    client.create_subscription(WhipState, '/whip_state', states.append, 10_000)
    assert wait_until(lambda: client.count_publishers('/mocap/markers') == 1, 10.0)
    from whip_optimizer.node_episodes import NodeEpisodes
    episodes = NodeEpisodes(client, control_period=PERIOD)
    # A first episode until its last frame arrives: a writer that has not yet found this
    # client's new reader sends it nothing (a clean-clone run on a loaded machine had 3 of
    # the stand-in's 289 frames missing), and frames come in order.
    episodes.run(Movement.from_params(TABLE1[3]), target_position(3))
    assert wait_until(lambda: clouds and states and
                      to_nanoseconds(clouds[-1].header.stamp) ==
                      to_nanoseconds(states[-1].header.stamp), 10.0), len(clouds)
    clouds.clear()
    states.clear()
    episodes.run(Movement.from_params(TABLE1[3]), target_position(3))
    assert wait_until(lambda: len(clouds) > 100, 10.0), len(clouds)
    # The plant sends only the states the camera takes of a 1 kHz stream (its camera_rate):
    # one frame each.
    assert wait_until(lambda: len(clouds) == len(states), 10.0), (len(clouds), len(states))
    sent = [to_nanoseconds(s.header.stamp) for s in states]
    stream = range(FEED_NS, sent[-1] + 1, FEED_NS)
    assert sent == frame_stamps(stream, CaptureSettings().rate) and len(sent) < len(stream) / 4
    cloud = clouds[50]
    assert [f.name for f in cloud.fields] == ['x', 'y', 'z', 'id']
    points = np.frombuffer(bytes(cloud.data), [('x', '<f4'), ('y', '<f4'), ('z', '<f4'),
                                               ('id', '<u4')])
    assert set(points['id']) <= set(CaptureSettings().marker_nodes) and len(points) >= 4
    stamps = [to_nanoseconds(c.header.stamp) for c in clouds[:60]]
    assert set(np.diff(stamps)) <= {4_000_000, 5_000_000}          # 240 Hz in plant time


def test_a_strike_over_the_nodes_sees_what_the_in_process_one_sees(nodes, client, atlas,
                                                                    output_dir, tmp_path):
    plant = SimulatedPlant(whip_of(FACTORS), PERIOD, DURATION, mocap=CaptureSettings())
    here = Strike(target=TARGET, plant=plant, atlas=atlas, max_throws=4,
                  log_path=tmp_path / 'here.jsonl').run()
    assert here.throws >= 2 and here.sensing == 'mocap'
    there, _ = strike_over_the_nodes(TARGET, ATLAS, 'there.jsonl')
    for key in ('hit', 'throws', 'l_star', 'params', 'simulated_episodes', 'sensing', 'clock',
                'out_of_reach', 'reach_margin_m'):
        assert there[key] == here.as_dict()[key], key
    assert (there['sensing'], there['clock']) == ('mocap', 'lockstep')
    settings_here, records_here = read_log(tmp_path / 'here.jsonl')
    settings_there, records_there = read_log(output_dir / 'there.jsonl')
    assert {**settings_there, 'backend': 'inprocess'} == settings_here
    assert untimed(records_there) == untimed(records_here)    # markers, fits, provenance
    fitted = [r for r in records_there if r['kind'] == 'throw'][-1]['planned_on']
    assert fitted['link_length'] == pytest.approx(1.04, rel=0.02)      # from the markers


def test_the_real_time_setup_keeps_the_stand_in_off_the_plants_cpu():
    cpus = sorted(os.sched_getaffinity(0))
    setup = setup_of(realtime=1.0, mocap=True)
    assert setup['whip_mocap']['cpu'] != setup['whip_plant']['cpu'] or len(cpus) == 1
    assert 'whip_mocap' not in setup_of(realtime=1.0) and 'whip_mocap' not in setup_of(mocap=True)


def test_the_stand_in_moves_to_the_cpu_it_is_given_and_refuses_one_it_may_not_use(nodes,
                                                                                   client):
    pid = nodes.processes['whip_mocap'].pid

    def placement():
        found = set()
        for thread in os.listdir(f'/proc/{pid}/task'):
            try:
                found.add(frozenset(os.sched_getaffinity(int(thread))))
            except ProcessLookupError:
                pass                                # a thread that ended meanwhile
        return found
    started = placement()
    try:
        for cpu in sorted(os.sched_getaffinity(0)):   # from one CPU to the next: each applied
            assert set_parameter(client, 'whip_mocap', 'cpu', cpu).successful
            assert placement() == {frozenset({cpu})}
        refused = set_parameter(client, 'whip_mocap', 'cpu', 1023)
        assert not refused.successful and 'CPU 1023 is not available' in refused.reason
        assert placement() == {frozenset({cpu})}                    # unchanged
    finally:
        assert set_parameter(client, 'whip_mocap', 'cpu', -1).successful
    assert placement() == started
