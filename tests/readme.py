"""
README's shell blocks, as the tests that run them read them.

A test that runs a README command takes it from here by its text, `readme.line(TEXT)` or
`readme.argv(TEXT, ...)`, or a whole block between `<!-- NAME -->` markers with
`readme.block(NAME)`; tests/test_docs.py reads those calls out of the test files and fails
on any README command that none of them names. Each function checks that README still shows
what it is asked for, so a test cannot go on running a command README has dropped.
"""
from pathlib import Path
import re
import shlex

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / 'README.md'


def _commands(text: str) -> list:
    """Return the command lines of the ```sh blocks in `text`, comments dropped."""
    lines = []
    for block in re.findall(r'```sh\n(.*?)```', text, re.S):
        for line in block.splitlines():
            line = re.sub(r'\s+#.*$', '', line).strip()
            if line and not line.startswith('#'):
                lines.append(line)
    return lines


def commands() -> list:
    """Return every command line README's shell blocks show."""
    return _commands(README.read_text())


def line(text: str) -> str:
    """Return README's command line `text`; fail if README does not show it."""
    assert text in commands(), f'README shows no command line {text!r}'
    return text


def argv(text: str, *extra: str, replace: dict = None) -> list:
    """
    Return README's line `text` as an argument list, run as a user types it.

    `replace` puts real values for README's placeholders (FILE, runs/BAG, whip.json) and
    `extra` appends options (a short budget where the line searches); a trailing `&` (run
    in the background) is the caller's to honour.
    """
    words = shlex.split(line(text).rstrip('&').strip())
    replace = replace or {}
    return [replace.get(word, word) for word in words] + list(extra)


def block(name: str) -> list:
    """Return the command lines between README's two `<!-- NAME -->` markers."""
    parts = README.read_text().split(f'<!-- {name} -->')
    assert len(parts) == 3, f'README has no block marked <!-- {name} --> twice'
    found = _commands(parts[1])
    assert found, f'README block {name!r} shows no command'
    return found
