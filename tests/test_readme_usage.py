"""
README's "Using it" block, line by line, as a user types it, against the built workspace.

`whip up &` starts the system in the background for the module (its runs/ in a directory of
the module's, the working directory of every line); each line is then run as written, with
a short budget where it searches (`--max-evaluations`, `--max-throws`, a 1 ms control
period), real files for README's placeholders (FILE, whip.json, runs/BAG), and for the
strikes a target near a one-movement atlas, so that planning takes seconds, not minutes.
`whip ros nodes`, `whip campaign` and `whip adapt`, `whip paper; whip beyond` and `whip
bench` are run by test_ros_verbs, test_campaign, test_reports and test_readme_bench.
"""
import json
import os
from pathlib import Path
import re
import signal
import subprocess
import time

import pytest
import readme
from websockets.sync.client import connect
from whip_common.movement import Movement
from whip_common.study import TABLE1
from whip_strike.atlas import Atlas, summarise
from whip_strike.simulator import Simulator

SHORT = ['--control-period', '0.001']
NEAR = '1.05,0.92,1.42'          # m: near target 3, where the one-movement atlas passes
ATLAS = 'near-atlas.npz'
WHIP = {'link_length': 0.074}    # the plant's whip of --whip whip.json: not the model


@pytest.fixture(scope='module')
def home(tmp_path_factory):
    """Return the working directory of every line, with runs/ and README's placeholder files."""
    root = tmp_path_factory.mktemp('using-it')
    (root / 'runs').mkdir()
    (root / 'whip.json').write_text(json.dumps(WHIP))
    atlas = Atlas({'primitive': 'single', 'control_period': 0.001})
    sweep = Simulator(control_period=0.001).sweep(Movement.from_params(TABLE1[3]))
    atlas.add(TABLE1[3], 0, summarise(sweep.positions, False))
    atlas.write(root / 'runs' / ATLAS)
    return root


@pytest.fixture(scope='module')
def system(isolated_ros_domain, home):
    """README's `whip up &`: the three nodes until the module ends; stopped with Ctrl-C."""
    up = subprocess.Popen(readme.argv('whip up &'), cwd=home, env=environment(home),
                          stderr=subprocess.PIPE, stdout=subprocess.DEVNULL, text=True)
    try:
        line = up.stderr.readline()                 # "running ..." once all are active
        assert line.startswith('running'), line + up.stderr.read()
        yield up
    finally:
        up.send_signal(signal.SIGINT)
        try:
            assert up.wait(30) == 0, up.stderr.read()
        finally:
            up.kill()
            up.wait()


def environment(home: Path) -> dict:
    return {**os.environ, 'WHIP_ROOT': str(home)}


def run(home: Path, words: list, timeout: float = 300) -> subprocess.CompletedProcess:
    """Run one line in `home`; it must succeed."""
    done = subprocess.run(words, cwd=home, env=environment(home), capture_output=True,
                          text=True, timeout=timeout)
    assert done.returncode == 0, (words, done.stderr[-3000:])
    return done


def last_json(done) -> dict:
    return json.loads(done.stdout.strip().splitlines()[-1])


def test_an_optimise_goal_records_a_bag_that_replay_and_report_take(system, home):
    found = run(home, readme.argv('whip optimise --target 3 --record best',
                                  '--max-evaluations', '2', *SHORT))
    bag = Path(re.search(r'^bag of the best episode: (\S+)$', found.stderr, re.M).group(1))
    assert bag.parent == home / 'runs' and (bag / 'metadata.yaml').is_file()
    assert 'target 3: 2 evaluations of at most 2' in found.stdout
    here = {'runs/BAG': f'runs/{bag.name}'}
    replayed = run(home, readme.argv('whip replay runs/BAG --rate 0.5', replace=here))
    assert re.search(rf'published \d+ messages from runs/{bag.name}', replayed.stdout +
                     replayed.stderr)
    run(home, readme.argv('whip report runs/BAG --video', replace=here))
    figures = {p.name for p in (home / 'runs' / 'figures').iterdir()}
    assert {f'{bag.name}-throw.mp4', f'{bag.name}-throw-slow4x.mp4'} <= figures, figures


def test_a_strike_over_the_nodes(system, home):
    done = run(home, readme.argv('whip strike --backend nodes --target 5', '--json', '--atlas',
                                 ATLAS, '--max-throws', '1', *SHORT, replace={'5': NEAR}))
    summary = last_json(done)
    assert summary['throws'] == 1 and summary['target'] == [1.05, 0.92, 1.42]
    assert Path(summary['log']).parent == home / 'runs'


def test_the_live_view_serves_the_system_until_ctrl_c(system, home):
    view = subprocess.Popen(readme.argv('whip view'), cwd=home, env=environment(home),
                            stderr=subprocess.PIPE, stdout=subprocess.DEVNULL, text=True)
    try:
        line = view.stderr.readline()
        assert 'ws://127.0.0.1:8765' in line, line
        with connect('ws://127.0.0.1:8765', subprotocols=['foxglove.sdk.v1'],
                     open_timeout=10) as socket:
            topics = set()
            deadline = time.monotonic() + 20
            while '/joint_states' not in topics and time.monotonic() < deadline:
                frame = socket.recv(timeout=10)
                if isinstance(frame, str) and json.loads(frame)['op'] == 'advertise':
                    topics |= {c['topic'] for c in json.loads(frame)['channels']}
        assert '/joint_states' in topics, topics
        view.send_signal(signal.SIGINT)
        assert view.wait(20) == 0, view.stderr.read()
    finally:
        view.kill()
        view.wait()


def test_an_episode_and_a_search_in_process(home):
    episode = run(home, readme.argv('whip episode --target 6 --params -0.943 1.060 0.349 '
                                    '0.995 1.740 -0.970 -0.272 0.948 0.525'))
    assert re.search(r'L\* = 0\.10\d+ m', episode.stdout), episode.stdout
    summary = last_json(run(home, readme.argv('whip reproduce --target 6 --json',
                                              '--max-evaluations', '3')))
    assert summary['evaluations'] == 3 and summary['stopped'] == 'budget'


def test_strikes_in_process_on_a_whip_the_planner_does_not_know(home):
    atlas = str(home / 'runs' / ATLAS)
    summary = last_json(run(home, readme.argv(
        'whip strike --target 1.6,1.0,0.3 --whip whip.json --mocap --json', '--atlas', atlas,
        '--max-throws', '2', *SHORT, replace={'1.6,1.0,0.3': NEAR})))
    assert 1 <= summary['throws'] <= 2 and summary['simulated_episodes'] > 0
    done = run(home, readme.argv('whip strike --target 4 --workers 2', '--atlas', atlas,
                                 '--max-throws', '1', *SHORT, replace={'4': NEAR}))
    assert re.search(r'after 1 throws and \d+ simulated episodes', done.stdout), done.stdout



def test_atlas_info_describes_the_installed_atlas_and_draws_it_here(home):
    done = run(home, readme.argv('whip atlas info'))
    assert re.search(r'strike-atlas\.npz: \d+ movements', done.stdout), done.stdout
    assert (home / 'strike-atlas.npz.png').stat().st_size > 10_000


def test_a_campaign_prints_the_same_json_in_process_and_over_the_nodes(system, home):
    """The one result schema: the campaign's JSON from either path, the same but for times."""
    line = readme.argv('whip campaign --targets 1 2 3 4 5 6 --json', '--max-evaluations', '4',
                       *SHORT)
    here = last_json(run(home, line))
    there = last_json(run(home, line + ['--backend', 'nodes']))
    untimed = lambda summary: {k: v for k, v in summary.items()  # noqa: E731
                               if k not in ('wall_s', 'log')}
    assert untimed(there) == untimed(here) and here['evaluations'] == 4
