"""
A strike thrown on the wall clock and seen by the motion capture: `whip up --realtime --mocap`.

The four processes of a robot's setup on this machine: the plant at 1 kHz on the wall clock
with a driver's real-time setup, the controller, the optimiser and the motion capture
stand-in. The strike's JSON says so (`clock` "wall", `sensing` "mocap") and gives each
throw's deadline figures; its log records them beside the markers seen.
"""
import json
import subprocess

from helpers import one_movement_atlas
import pytest
from whip_search.evaluation_log import read_log
from whip_strike.simulator import whip_of
from whip_tools.launcher import MOCAP, NODES
from whip_tools.launcher import node_parameters as setup_of

pytestmark = pytest.mark.alone          # on the wall clock

PERIOD = 0.001
DURATION = 1.2
TARGET = '1.05,0.92,1.42'               # near target 3, where the one-movement atlas passes
ATLAS = 'tiny-atlas.npz'
STARTED_NODES = NODES + (MOCAP,)


def node_parameters(output_dir):
    parameters = setup_of(control_period=PERIOD, realtime=1.0, mocap=True,
                          whip=whip_of({'link_length': 1.04}))
    parameters['whip_plant']['episode_duration'] = DURATION
    return parameters


@pytest.fixture(scope='module')
def atlas(output_dir):
    """Return an atlas of one movement (Table 1's target 3), in the optimiser's output_dir."""
    return one_movement_atlas(output_dir / ATLAS, PERIOD, DURATION)


def test_a_strike_on_the_wall_clock_reports_each_throws_deadlines(nodes, atlas, output_dir):
    run = subprocess.run(['whip', 'strike', '--backend', 'nodes', '--target', TARGET,
                          '--atlas', ATLAS, '--max-throws', '3', '--log', 'wall.jsonl',
                          '--json'], capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr
    summary = json.loads(run.stdout.splitlines()[-1])
    assert (summary['clock'], summary['sensing']) == ('wall', 'mocap')
    assert [d['throw'] for d in summary['deadlines']] == list(range(1, summary['throws'] + 1))
    assert all({'deadline_misses', 'longest_miss_run', 'guard_tripped'} <= set(d)
               for d in summary['deadlines'])
    settings, records = read_log(output_dir / 'wall.jsonl')
    assert settings['clock'] == 'wall' and settings['sensing'] == 'mocap'
    throws = [r for r in records if r['kind'] == 'throw']
    assert len(throws) == summary['throws']
    for throw, deadlines in zip(throws, summary['deadlines']):
        assert throw['deadline_misses'] == deadlines['deadline_misses']
        assert 'marker_nodes' in throw['frames']
