"""
Links left in the output directory by a peer: refused, and nothing goes through them.

A peer that may write into the output directory leaves symbolic links there, named as the
system's files are: each request naming one is refused, named, before any episode runs,
and nothing is written or read through the link (logs, rewrites, strike logs, atlases,
bags, figures).
"""
import subprocess

import pytest
from whip_msgs.action import Optimise, Strike
from whip_tools.ros_client import ActionGoal, OptimiseGoal

PERIOD = 1e-3


def node_parameters(output_dir):
    return {'whip_plant': {'control_period': PERIOD}}


@pytest.fixture
def outside(tmp_path):
    """Return a place outside the output directory for a link to point at (empty)."""
    return tmp_path / 'outside'


def search(client, budget=1, **fields):
    goal = OptimiseGoal(client, Optimise.Goal(target=3, max_evaluations=budget,
                                              control_period=PERIOD, **fields))
    result = goal.run(120.0)
    goal.destroy()
    return goal.status, result


def strike(client, **fields):
    goal = ActionGoal(client, Strike, 'strike', Strike.Goal(target=3, max_throws=1,
                                                            control_period=PERIOD, **fields))
    result = goal.run(120.0)
    goal.destroy()
    return goal.status, result


def refused(status, result) -> bool:
    return status == 'aborted' and 'symbolic link' in result.message \
        and result.message.startswith('request refused')


def refused_before_the_search(client, link, outside, **goal) -> None:
    """Link `link` to `outside`, search with `goal`: refused with no evaluation run."""
    link.symlink_to(outside)
    status, result = search(client, **goal)
    assert refused(status, result), result.message
    assert result.evaluations == 0


def test_a_log_that_is_a_link_is_refused_before_the_search(client, output_dir, outside):
    refused_before_the_search(client, output_dir / 'evil.jsonl', outside, log_name='evil.jsonl')
    assert not outside.exists()


def test_a_rewrite_that_is_a_link_is_refused_and_the_log_kept(client, output_dir, outside):
    status, result = search(client, log_name='rw.jsonl')
    assert status == 'succeeded', result.message
    log = output_dir / 'rw.jsonl'
    before = log.read_bytes()
    (output_dir / 'rw.jsonl.rewrite').symlink_to(outside)
    status, result = search(client, budget=2, log_name='rw.jsonl', resume=True)
    assert refused(status, result), result.message
    assert not outside.exists() and not log.is_symlink() and log.read_bytes() == before


def test_a_bag_that_is_a_link_is_refused_before_the_search(client, output_dir, outside):
    outside.mkdir()
    refused_before_the_search(client, output_dir / 'evil-bag', outside, record='best',
                              bag_name='evil-bag')
    assert list(outside.iterdir()) == []


def test_a_strike_log_that_is_a_link_is_refused(client, output_dir, outside):
    (output_dir / 'evil-strike.jsonl').symlink_to(outside)
    status, result = strike(client, log_name='evil-strike.jsonl')
    assert refused(status, result), result.message
    assert result.throws == 0 and not outside.exists()


def test_an_atlas_that_is_a_link_is_not_read(client, output_dir, outside):
    from whip_strike.atlas import default_atlas_path
    (output_dir / 'ext.npz').symlink_to(default_atlas_path())
    status, result = strike(client, atlas='ext.npz')
    assert refused(status, result), result.message
    assert result.throws == 0


def test_figures_are_not_written_through_a_link(tmp_path, outside):
    """`whip report`'s figure named as a link: one line, nothing written outside."""
    from whip_common.movement import Movement
    from whip_common.study import TABLE1
    from whip_common.targets import target_position
    from whip_search.episode import EpisodeRunner
    from whip_tools.episode_bag import record_episode
    _, bag = record_episode(EpisodeRunner(control_period=PERIOD),
                            Movement.from_params(TABLE1[3]), target_position(3),
                            tmp_path / 'bag')
    out = tmp_path / 'figures'
    out.mkdir()
    done = subprocess.run(['whip', 'report', str(bag), '--out', str(out)],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    figure = sorted(out.glob('*.png'))[0]
    figure.unlink()
    figure.symlink_to(outside)
    done = subprocess.run(['whip', 'report', str(bag), '--out', str(out)],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode != 0 and not outside.exists()
    assert done.stderr.startswith('whip report: ') and 'symbolic link' in done.stderr
    assert done.stderr.count('\n') == 1, done.stderr
