"""The strike's parts without ROS: atlas cells, its build, the planner, identification."""
import json
from pathlib import Path

import numpy as np
import pytest
from whip_common.episodes import GuardTripped
from whip_common.movement import Movement
from whip_common.study import TABLE1
from whip_strike.atlas import Atlas, CELL, cell_centre, GRID, PASS_RADIUS, summarise
from whip_strike.atlas_build import AtlasBuild
from whip_strike.identify import identify
from whip_strike.planner import BeyondTheAtlas, Planner, PlannerSettings
from whip_strike.simulator import SimulatedPlant, Simulator, whip_of
from whip_strike.strike import read_strike, Strike

PERIOD = 0.001          # s: 1 kHz keeps these episodes short
SHORT = 1.2             # s of episode: the strikes of Table 1 pass their targets before


def serial(function, jobs):
    return [function(job) for job in jobs]


def test_cells_keep_the_nearest_pass_to_their_centres():
    points = np.array([[0.51, 0.02, 0.3], [0.53, 0.02, 0.3], [1.2, -0.4, 0.9]])
    summary = summarise(np.repeat(points[None], 5, axis=0), False)
    axis = np.arange(GRID)
    cells = np.stack(np.meshgrid(axis, axis, axis, indexing='ij'), axis=-1).reshape(-1, 3)
    near = cells[np.all(np.abs(cell_centre(cells)[:, None] - points).min(axis=1) < 0.2, axis=1)]
    nearest = np.linalg.norm(cell_centre(near)[:, None] - points, axis=2).min(axis=1)
    expected = {(i * GRID + j) * GRID + k: d for (i, j, k), d in zip(near, nearest)
                if d <= PASS_RADIUS}
    assert sorted(summary.cells.tolist()) == sorted(expected)
    for cell, count in zip(summary.cells, summary.distances):
        assert abs(count * 1e-4 - expected[cell]) <= 1e-4


def test_nearest_reads_a_movements_pass_without_an_episode(tmp_path):
    atlas = Atlas({'primitive': 'single', 'control_period': PERIOD})
    line = np.array([[[0.4 + 0.01 * i, 0.3, 0.2]] for i in range(100)])
    atlas.add(TABLE1[1], 0, summarise(line, False))
    atlas.add(TABLE1[2], 0, summarise(line + [0.0, 0.5, 0.0], False))
    found = atlas.nearest((0.9, 0.33, 0.2), 2)
    assert [c.movement for c in found] == [0, 1]
    assert 0.03 <= found[0].distance <= 0.03 + 2 * CELL and found[1].distance > 0.4
    atlas.write(tmp_path / 'a.npz')
    again = Atlas.read(tmp_path / 'a.npz')
    assert again.sha256 == atlas.sha256 and again.nearest((0.9, 0.33, 0.2), 2) == found


def test_an_interrupted_build_resumes_to_the_same_atlas(tmp_path):
    whole = AtlasBuild(tmp_path / 'whole.npz', 9, control_period=PERIOD, batch=3).run(serial)
    assert whole.size == 9 and whole.meta['complete'] and whole.origin.count(1) == 6
    calls = []

    def interrupted(function, jobs):
        calls.append(len(jobs))
        if len(calls) == 3:
            raise KeyboardInterrupt
        return serial(function, jobs)
    with pytest.raises(KeyboardInterrupt):
        AtlasBuild(tmp_path / 'cut.npz', 9, control_period=PERIOD, batch=3,
                   checkpoint_s=0.0).run(interrupted)
    assert Atlas.read(tmp_path / 'cut.npz').size == 6
    with pytest.raises(ValueError, match='exists'):
        AtlasBuild(tmp_path / 'cut.npz', 9, control_period=PERIOD, batch=3)
    resumed = AtlasBuild(tmp_path / 'cut.npz', 9, control_period=PERIOD, batch=3,
                         resume=True).run(serial)
    assert resumed.sha256 == whole.sha256 and resumed.params == whole.params
    assert np.array_equal(resumed.movements, whole.movements)


def test_the_planner_brings_a_near_miss_onto_the_target():
    simulator = Simulator(control_period=PERIOD, duration=SHORT)
    start = Movement.from_params(TABLE1[3])
    sweep = simulator.sweep(start)
    pass_ = sweep.nearest((1.2, 1.0, 1.2))
    # A point 0.15 m off the sweep, across the node's path there: a near miss to bring on.
    offset = np.cross(sweep.positions[pass_.step + 1, pass_.node] -
                      sweep.positions[pass_.step, pass_.node], [0.0, 0.0, 1.0])
    target = np.asarray(pass_.point) + 0.15 * offset / np.linalg.norm(offset)
    assert not sweep.nearest(target).hit
    plan = Planner(simulator, settings=PlannerSettings(budget=60)).plan(target, [TABLE1[3]])
    assert plan.distance <= plan_aim() and plan.hit, plan.history
    assert plan.episodes == len(plan.history) <= 60


def plan_aim():
    return PlannerSettings().aim


def test_identification_finds_the_whip_that_made_the_frames():
    truth = {'node_mass': 1.17, 'link_length': 0.93, 'stiffness': 0.81, 'damping': 1.24}
    plant = SimulatedPlant(whip_of(truth), PERIOD, SHORT)
    movement = Movement.from_params(TABLE1[1])
    result, frames = plant.throw(movement, (5.0, 0.0, 0.0))
    assert not result.hit and len(frames.stamps_ns) == 72
    found = identify([(movement, frames)], PERIOD, SHORT)
    assert found.rms_m < 1e-6
    for name, value in truth.items():
        assert found.factors[name] == pytest.approx(value, rel=1e-3), found.factors


def test_a_strike_resumed_after_its_first_throw_ends_as_an_uninterrupted_one(tmp_path):
    atlas = Atlas({'primitive': 'single', 'control_period': PERIOD})
    atlas.add(TABLE1[3], 0, summarise(Simulator(control_period=PERIOD, duration=SHORT).sweep(
        Movement.from_params(TABLE1[3])).positions, False))
    whip = whip_of({'link_length': 1.04, 'node_mass': 1.1})

    def strike(log, **options):
        return Strike(target=(1.05, 0.92, 1.42), plant=SimulatedPlant(whip, PERIOD, SHORT),
                      atlas=atlas, max_throws=3, log_path=tmp_path / log,
                      planner=PlannerSettings(candidates=1), **options)      # one: quicker
    whole = strike('whole.jsonl').run()
    assert whole.hit and whole.throws >= 2 and whole.simulated_episodes > whole.throws
    thrown = []
    # Planned on two processes: stopped, then resumed, it gives the serial strike's log.
    cut = strike('cut.jsonl', workers=2).run(
        on_throw=lambda record, best: thrown.append(record), should_stop=lambda: bool(thrown))
    assert cut.stopped and cut.throws == 1
    resumed = strike('cut.jsonl', resume=True, workers=2).run()
    assert _untimed(tmp_path / 'cut.jsonl') == _untimed(tmp_path / 'whole.jsonl')
    assert resumed.replayed == 1 and resumed.throws == whole.throws
    assert (resumed.params, resumed.l_star, resumed.hit) == (whole.params, whole.l_star,
                                                             whole.hit)
    assert resumed.simulated_episodes == whole.simulated_episodes
    assert read_strike(tmp_path / 'cut.jsonl').params == whole.params
    again = strike('cut.jsonl', resume=True).run()          # a finished strike: read
    assert again.replayed == whole.throws and again.params == whole.params
    with pytest.raises(ValueError, match='exists'):
        strike('cut.jsonl')


def test_a_miss_the_throws_confirm_goes_on_about_the_best_throw_not_with_a_new_plan(tmp_path):
    atlas = Atlas({'primitive': 'single', 'control_period': PERIOD})
    atlas.add(TABLE1[3], 0, summarise(Simulator(control_period=PERIOD, duration=SHORT).sweep(
        Movement.from_params(TABLE1[3])).positions, False))
    records = []

    # The plant is the model, and a plan of 10 episodes stops short of a point 0.3 m off.
    def strike(log, resume=False):
        return Strike(target=(1.2, 1.3, 1.2), plant=SimulatedPlant(whip_of({}), PERIOD, SHORT),
                      atlas=atlas, max_throws=3, log_path=tmp_path / log, resume=resume,
                      planner=PlannerSettings(budget=10))
    result = strike('log.jsonl').run(on_episode=records.append,
                                     on_throw=lambda record, best: records.append(record))
    throws = [i for i, r in enumerate(records) if r['kind'] == 'throw']
    assert len(throws) == result.throws == 3 and not result.hit
    after_first = records[throws[0] + 1:]
    assert {r.get('purpose') for r in after_first if r['kind'] == 'simulated'} == {'identify'}
    assert records[throws[1]]['params'] != records[throws[0]]['params']
    # Cut after BOBYQA's first throw, the log resumes to the same strike: that throw followed
    # no plan, so the fit before it is simulated again and BOBYQA goes on.
    lines = (tmp_path / 'log.jsonl').read_text().splitlines(keepends=True)
    (tmp_path / 'cut.jsonl').write_text(''.join(lines[:throws[1] + 2]))   # settings line
    assert strike('cut.jsonl', resume=True).run().replayed == 2
    assert _untimed(tmp_path / 'cut.jsonl') == _untimed(tmp_path / 'log.jsonl')


class TripsTheFirstThrow(SimulatedPlant):
    """A plant on the wall clock whose guard stops the first throw (a stalled loop)."""

    clock = 'wall'

    def throw(self, movement, xyz):
        result, frames = super().throw(movement, xyz)
        if not getattr(self, 'tripped', False):
            self.tripped = True
            error = GuardTripped('the real-time guard stopped the episode: 21 consecutive')
            error.result, error.frames = result, frames.until(round(0.3 * 1e9))
            raise error
        return result, frames


def test_a_throw_the_guard_stopped_is_thrown_again_and_not_identified_from(tmp_path):
    atlas = Atlas({'primitive': 'single', 'control_period': PERIOD})
    atlas.add(TABLE1[3], 0, summarise(Simulator(control_period=PERIOD, duration=SHORT).sweep(
        Movement.from_params(TABLE1[3])).positions, False))
    plant = TripsTheFirstThrow(whip_of({}), PERIOD, SHORT)
    records = []
    result = Strike(target=(1.05, 0.92, 1.42), plant=plant, atlas=atlas, max_throws=2,
                    log_path=tmp_path / 'tripped.jsonl').run(
        on_throw=lambda record, best: records.append(record))
    assert [r['guard_tripped'] for r in records] == [True, False] and result.throws == 2
    assert records[1]['params'] == records[0]['params']


def _untimed(log_path) -> list:
    """Return a log's records without what the clock decides (wall and planning times)."""
    records = [json.loads(line) for line in Path(log_path).read_text().splitlines()]
    return [{k: v for k, v in r.items() if k not in ('wall_s', 'planning_s')} for r in records]


def test_a_target_the_atlas_does_not_cover_is_named_before_any_throw(tmp_path):
    atlas = Atlas({'primitive': 'single', 'control_period': PERIOD})
    atlas.add(TABLE1[1], 0, summarise(np.full((10, 1, 3), [0.4, 0.3, 0.2]), False))
    thrown = []
    strike = Strike(target=(-2.0, 0.0, 0.0), plant=SimulatedPlant(whip_of({}), PERIOD, SHORT),
                    atlas=atlas, log_path=tmp_path / 'far.jsonl')
    with pytest.raises(BeyondTheAtlas, match=r'within 0\.50 m of the target \(-2\.000, 0\.000'):
        strike.run(on_throw=lambda record, best: thrown.append(record))
    assert thrown == []
