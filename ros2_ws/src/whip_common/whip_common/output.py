"""Where runs write their evaluation logs and bags, and the names they may have there."""
import os
from pathlib import Path
import re

# A file a request or an option names inside an output directory: a name, never a path.
NAME = re.compile(r'[A-Za-z0-9][A-Za-z0-9._-]{0,127}')
SHOWN = 60                  # characters of a refused name that a message repeats


def runs_directory() -> Path:
    """Return runs/ at the repository root (WHIP_ROOT, set by scripts/env.sh) or here."""
    return Path(os.environ.get('WHIP_ROOT', '.')) / 'runs'


def shown(text: str) -> str:
    """Return `text` as a message repeats it: quoted, cut after SHOWN characters."""
    if len(text) <= SHOWN:
        return repr(text)
    return f'{text[:SHOWN]!r}... ({len(text)} characters)'


def check_name(name: str, what: str, suffix: str = '') -> str:
    """Return `name` if it is a plain file name ending in `suffix`; ValueError otherwise."""
    stem = name[:len(name) - len(suffix)] if name.endswith(suffix) else None
    if stem is None or not NAME.fullmatch(stem):
        ending = f', ending in {suffix}' if suffix else ''
        raise ValueError(f'{what} {shown(name)}: use letters, digits, ".", "_" and "-" '
                         f'only{ending} (a name, not a path)')
    return name
