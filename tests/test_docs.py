"""README is a short manual; docs/ links resolve; the parameter tables are the nodes' own."""
from pathlib import Path
import re

from whip_tools.interfaces_doc import MARKER, parameter_tables

ROOT = Path(__file__).resolve().parents[1]
DOCS = [ROOT / 'README.md', ROOT / 'CHANGELOG.md', *sorted((ROOT / 'docs').glob('*.md'))]


def test_readme_is_at_most_200_lines_with_the_two_commands_first():
    lines = (ROOT / 'README.md').read_text().splitlines()
    assert len(lines) <= 200, len(lines)
    assert lines[3].startswith('make demo') and lines[4].startswith('make test')


def test_every_relative_link_resolves():
    for page in DOCS:
        for target in re.findall(r'\]\(([^)#\s]+)(?:#[^)]*)?\)', page.read_text()):
            if not target.startswith(('http://', 'https://')):
                assert (page.parent / target).exists(), f'{page.name}: {target}'


def test_the_parameter_tables_are_what_the_nodes_declare(isolated_ros_domain):
    text = (ROOT / 'docs' / 'interfaces.md').read_text()
    block = text.split(MARKER)[1].strip('\n')
    assert block == parameter_tables().strip('\n'), \
        'docs/interfaces.md: run python -m whip_tools.interfaces_doc'


def readme_whip_commands() -> list:
    """Return every `whip ...` command README's code blocks show, as argument lists."""
    import shlex
    blocks = re.findall(r'```[a-z]*\n(.*?)```', (ROOT / 'README.md').read_text(), re.S)
    commands = []
    for line in '\n'.join(blocks).splitlines():
        line = re.sub(r'\s+#.*$', '', line).rstrip(' &')
        for command in line.split('; '):
            if not command.startswith('whip '):
                continue
            words = shlex.split(command)[1:]
            if '|' in words:               # `whip bench episode | nodes`: each alternative
                first = words.index('|') - 1
                commands += [words[:first] + [w] for w in words[first:] if w != '|']
            else:
                commands.append(words)
    return commands


def test_every_whip_command_readme_shows_is_one_the_cli_takes():
    from whip_tools.cli import build_parser, check_long_options
    commands = readme_whip_commands()
    assert len(commands) >= 20 and ['campaign', '--targets', '1', '2', '3', '4', '5', '6',
                                    '--json'] in commands
    parser = build_parser()
    for words in commands:
        try:
            check_long_options(parser, words)
            parser.parse_args(words)
        except SystemExit:
            raise AssertionError(f'README: whip {" ".join(words)} is refused') from None


def readme_lines_named_by_tests() -> set:
    """
    Return README's command lines that a test runs: those it names through tests/readme.py.

    `readme.line(TEXT)` and `readme.argv(TEXT, ...)` name one line, `readme.block(NAME)`
    every line of a marked block; `make test` is what .ci/run runs.
    """
    import ast

    import readme
    named = set()
    for path in sorted((ROOT / 'tests').glob('*.py')):
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if not (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute)
                    and isinstance(node.func.value, ast.Name) and node.func.value.id == 'readme'
                    and node.args and isinstance(node.args[0], ast.Constant)):
                continue
            if node.func.attr in ('line', 'argv'):
                named.add(node.args[0].value)
            elif node.func.attr == 'block':
                named.update(readme.block(node.args[0].value))
    if '\nmake test\n' in (ROOT / '.ci' / 'run').read_text():
        named.add('make test')
    return named


def test_every_command_readme_shows_is_run_by_a_test():
    import readme
    shown = readme.commands()
    assert len(shown) >= 40, shown
    unrun = [line for line in shown if line not in readme_lines_named_by_tests()]
    assert not unrun, 'README commands that no test runs (name each through tests/readme.py):' \
        + ''.join(f'\n  {line}' for line in unrun)
