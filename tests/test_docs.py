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
