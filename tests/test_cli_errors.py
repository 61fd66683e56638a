"""The `whip` error contract: one line `whip COMMAND: ...`, status 2 (usage) or 1, no traceback."""
import json
from pathlib import Path
import shutil
import subprocess

import pytest
from whip_tools.cli import main

PARAMS = ['--params', *['0.5'] * 9]


@pytest.fixture(scope='module')
def files(tmp_path_factory):
    root = tmp_path_factory.mktemp('bad-input')
    (root / 'not-a-bag').mkdir()
    (root / 'cut.jsonl').write_text('{"evaluation": 1, "params": [0.1, 0.')
    good = root / 'good.jsonl'
    good.write_text(json.dumps({'evaluation': 1, 'params': [0.0] * 9, 'l_star': 1.0,
                                'hit': False, 'wall_s': 0.1}) + '\n')
    (root / 'movement.json').write_text('{"initial": [0, 0, 0, 0], "final": [0, 0, 0, 0], '
                                        '"duration": 0.5, "stiffness_scale": [8, 1]}')
    (root / 'broken.json').write_text('{"initial": [0, 0')
    (root / 'killed').mkdir()
    (root / 'killed' / 'killed.mcap').write_bytes(b'\x89MCAP0\r\n' + b'\0' * 40)
    (root / 'truncated').mkdir()
    (root / 'truncated' / 'metadata.yaml').write_text('rosbag2_bagfile_information: {}\n')
    (root / 'truncated' / 'truncated.mcap').write_bytes(b'\x89MCAP0\r\n' + b'\0' * 40)
    return root


CASES = [
    # (arguments, exit status, words the one line must hold)
    (['report', '/nonexistent'], 2, 'no such log or bag'),
    (['replay', '/nonexistent'], 2, 'no such bag'),
    (['bag', 'info', '/nonexistent'], 2, 'no such bag'),
    (['episode', '--target', 'abc', *PARAMS], 2, 'nor x,y,z'),
    (['episode', '--target', '3', '--frob'], 2, 'unknown option --frob'),
    (['reproduce', '--targt', '3'], 2, 'did you mean --target?'),
    (['reproduce', '--target', '3', '--save', '/nonexistent/best.json'], 2, 'no such directory'),
    (['reproduce', '--target', '3', '--record', '/nonexistent/bag'], 2, 'no such directory'),
    (['reproduce', '--target', '3', '--record', '{root}/killed'], 2, 'exists already'),
    (['replay', '{root}/not-a-bag'], 1, 'not a bag'),
    (['replay', '{root}/killed'], 1, 'whip bag repair'),
    (['report', '{root}/killed'], 1, 'whip bag repair'),
    (['replay', '{root}/truncated'], 1, 'cannot be read'),
    (['report', '{root}/cut.jsonl'], 1, 'cut off'),
    (['report', '{root}/good.jsonl', '--out', '/proc/x'], 2, '/proc/x'),
    (['episode', '--target', '3', '--control-period', 'inf', *PARAMS], 2, 'finite'),
    (['episode', '--target', '3', '--control-period', '0.00015', *PARAMS], 2, 'multiple'),
    (['episode', '--target', '3', '--control-period', '1e-5', *PARAMS], 2, 'must be in'),
    (['episode', '--target', '3', '--control-period', '10', *PARAMS], 2, 'must be in'),
    (['episode', '--target', '9', *PARAMS], 2, 'unknown target'),
    (['strike', '--target', '3', '--backend', 'nodes', '--workers', '2'], 2, 'planning_workers'),
    (['strike', '--target', '3', '--workers', '0'], 2, '--workers'),
    (['episode', '--target', '3', '--params', *['0.5'] * 8, '-1'], 2, 'positive'),
    (['episode', '--target', '3', '--params', '1', '2'], 2, 'expected 9'),
    (['reproduce', '--target', '3', '--max-evaluations', '0', '--log', '{root}/new.jsonl'], 2,
     '1..100000'),
    (['reproduce', '--target', '3', '--log', '{root}'], 2, 'directory'),
    (['reproduce', '--target', '3', '--resume'], 2, '--log'),
    (['reproduce', '--target', '3', '--log', '{root}/good.jsonl'], 1, 'exists already'),
    (['reproduce', '--target', '3', '--log', '{root}/good.jsonl', '--resume'], 1,
     'other settings'),
    (['optimise', '--max-evaluations', '-1'], 2, '1..100000'),
    (['optimise', '--max-evaluations', '5000000000'], 2, '1..100000'),
    (['up', '--lockstep-cpu', '99'], 2, 'CPU 99'),
    (['replay', '{root}/not-a-bag', '--rate', 'nan'], 2, 'finite'),
    (['bag', 'repair', '{root}/not-a-bag'], 1, 'no .mcap'),
    (['episode', '--target', '6', '--movement', '{root}/movement.json'], 2, 'stability guard'),
    (['episode', '--target', '6', '--movement', '{root}/broken.json'], 2, 'not JSON'),
    (['episode', '--target', '6', '--movement', '{root}/none.json'], 2, 'No such file'),
    (['episode', '--target', '6', '--movement', '{root}/movement.json', *PARAMS], 2,
     'not allowed with'),
    (['reproduce', '--target', '3', '--optimiser', 'nelder-mead'], 2, 'invalid choice'),
    (['reproduce', '--target', '3', '--optimiser', 'cma-es', '--seed', '0'], 2, '1..2147483647'),
    (['reproduce', '--target', '3', '--primitive', 'quadruple'], 2, 'invalid choice'),
    (['optimise', '--optimiser', 'cma-es', '--seed', 'x'], 2, 'invalid'),
    (['beyond', '--workers', '0'], 2, '1..100000'),
    (['frobnicate'], 2, 'invalid choice'),
]


@pytest.mark.parametrize('arguments, status, words', CASES,
                         ids=[' '.join(c[0][:3]) for c in CASES])
def test_bad_invocation_gives_one_line_and_a_status(files, capsys, arguments, status, words):
    argv = [a.format(root=files) for a in arguments]
    try:
        code = main(argv)
    except SystemExit as exit_:           # argparse's exit
        code = exit_.code
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert code == status, captured.err
    assert len(lines) == 1, captured.err
    assert lines[0].startswith(f'whip {argv[0]}' if argv[0] != 'frobnicate' else 'whip')
    assert words in lines[0] and 'Traceback' not in captured.err
    assert not (files / 'new.jsonl').exists()        # checked before anything is written


def test_the_installed_command_keeps_the_contract(files):
    run = subprocess.run([shutil.which('whip'), 'report', str(files / 'cut.jsonl')],
                         capture_output=True, text=True, timeout=60)
    assert run.returncode == 1 and run.stderr.count('\n') == 1
    assert run.stderr.startswith('whip report:') and 'Traceback' not in run.stderr


def test_bag_repair_recovers_a_killed_recording(tmp_path):
    from geometry_msgs.msg import Point
    from rclpy.serialization import serialize_message
    from whip_bag.bag import BagWriter, read_messages, repair_bag
    from whip_msgs.msg import WhipState
    bag = tmp_path / 'run'
    writer = BagWriter(bag, {'/whip_state': 'whip_msgs/msg/WhipState'})
    sent = [serialize_message(WhipState(nodes=[Point(x=float(i))] * 200)) for i in range(600)]
    for i, data in enumerate(sent):
        writer.write('/whip_state', i * 1000, data)
    # What SIGKILL leaves: the chunks written so far, no summary, no metadata.yaml.
    mcap = bag / 'run.mcap'
    written = mcap.read_bytes()
    writer.close()
    (bag / 'metadata.yaml').unlink()
    mcap.write_bytes(written)
    out, count = repair_bag(bag)
    recovered = [data for _, _, _, data in read_messages(out)]
    assert count == len(recovered) > 0
    assert recovered == sent[:count]                   # in order, byte for byte
    assert Path(out, 'metadata.yaml').exists()


def test_a_bug_ends_in_one_line_naming_the_file_with_its_traceback(tmp_path, monkeypatch,
                                                                   capsys):
    from whip_tools.commands import episode

    def bug(args):
        return {}['no such key']
    monkeypatch.setattr(episode, 'main', bug)
    monkeypatch.setenv('WHIP_ROOT', str(tmp_path))
    monkeypatch.delenv('WHIP_DEBUG', raising=False)
    assert main(['episode', '--target', '3', *PARAMS]) == 1
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("whip episode: unexpected KeyError: 'no such")
    kept = Path(lines[0].split('(traceback in ')[1].rstrip(')'))
    assert kept.parent == tmp_path / 'runs'
    assert 'Traceback' in kept.read_text() and "{}['no such key']" in kept.read_text()
    monkeypatch.setenv('WHIP_DEBUG', '1')
    assert main(['episode', '--target', '3', *PARAMS]) == 1
    printed = capsys.readouterr().err
    assert 'Traceback' in printed and printed.strip().splitlines()[-1].startswith('whip episode')


def test_a_target_with_a_negative_first_coordinate_is_taken_as_typed():
    from whip_tools.cli import build_parser, joined_negative_points
    argv = joined_negative_points(['strike', '--target', '-1.5,0,0', '--max-throws', '1'])
    assert build_parser().parse_args(argv).target == (-1.5, 0.0, 0.0)
    assert joined_negative_points(['episode', '--params', '-0.9', '1']) == \
        ['episode', '--params', '-0.9', '1']          # plain numbers argparse takes itself
