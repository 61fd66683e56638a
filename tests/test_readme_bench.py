"""
README's `whip bench episode | nodes | realtime | atlas | checks`, each benchmark run once.

A benchmark's figures are the machine's, not the code's: this checks that each runs on the
built workspace and prints the ratios and tables it promises (`--repeats 1`; the nodes
benchmark at 1 ms only, its 0.1 ms episodes ten times as many round trips on the same
code; the real-time benchmark on one movement), not what they come to. The real-time
benchmark runs with nothing beside it (marked alone): its loop keeps the wall clock, and a
loaded machine could trip its guard.
"""
import re
import subprocess

import pytest
import readme

PRINTS = {
    'episode': r'in-process episode / bare physics: median ratio [0-9.]+ over 1 runs',
    'nodes': r'distributed / in-process at 1\.0 ms \(both on CPU \d\): median ratio [0-9.]+',
    'realtime': r'\| real-time setup, mocap \| 1 \| system \| \d+ \| \d+ \|',
    'atlas': r'atlas build, 2 worker processes +[0-9.]+',
    'checks': r'a tick, all of them +[0-9.]+ us',
}


def benchmarks() -> list:
    """Return README's alternatives of the line, as `whip bench NAME`."""
    words = readme.line('whip bench episode | nodes | realtime | atlas | checks').split()
    return [name for name in words[2:] if name != '|']


def bench(name: str, *options) -> str:
    done = subprocess.run(['whip', 'bench', name, '--repeats', '1', *options],
                          capture_output=True, text=True, timeout=400)
    assert done.returncode == 0, done.stderr[-3000:]
    return done.stdout + done.stderr


def test_the_line_names_every_benchmark_checked_here():
    assert benchmarks() == list(PRINTS)


OPTIONS = {'nodes': ('--control-period', '0.001')}


@pytest.mark.parametrize('name', [n for n in PRINTS if n != 'realtime'])
def test_a_benchmark_prints_its_figures(isolated_ros_domain, name):
    printed = bench(name, *OPTIONS.get(name, ()))
    assert re.search(PRINTS[name], printed), printed[-3000:]


@pytest.mark.alone
def test_the_real_time_benchmark_prints_its_table(isolated_ros_domain):
    """The setup with the motion capture alone, on Table 1's movement 3 (all: about 150 s)."""
    printed = bench('realtime', '--setup', 'mocap', '--target', '3')
    assert re.search(PRINTS['realtime'], printed), printed[-3000:]
    assert 'real-time setup |' not in printed and '| plain |' not in printed
    assert re.findall(r'^\| (\d) \| [01] \| \d+ \|', printed, re.M) == ['3', '3'], printed


@pytest.mark.parametrize('option, value, benchmark', [('--setup', 'mocap', 'realtime'),
                                                      ('--target', '3', 'realtime'),
                                                      ('--control-period', '0.001', 'nodes')])
def test_an_option_is_refused_for_another_benchmark(option, value, benchmark):
    done = subprocess.run(['whip', 'bench', 'checks', option, value],
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 2 and done.stderr.strip() == \
        f'whip bench: {option} is for the {benchmark} benchmark, not checks', done.stderr
