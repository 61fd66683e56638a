"""
Where runs write their logs and bags, the names they may have there, and how they open.

Never through a symbolic link: a peer that may write into an output directory (a shared
runs/, a volume) could leave a link there, named as a log, a bag or an atlas is, that
points outside. `open_file` opens without following the link's last part (O_NOFOLLOW),
and `refuse_link` refuses a name that is a link before any work starts.
"""
import errno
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


class LinkRefused(OSError):
    """A file was to be opened through a symbolic link, which is never followed."""


MODES = {'r': os.O_RDONLY, 'w': os.O_WRONLY | os.O_CREAT | os.O_TRUNC,
         'a': os.O_WRONLY | os.O_CREAT | os.O_APPEND, 'x': os.O_WRONLY | os.O_CREAT | os.O_EXCL}


def open_file(path, mode: str = 'r', encoding: str = None):
    """Open `path` as open() does ('r', 'w', 'a', 'x', text or 'b'), never through a link."""
    flags = MODES[mode[0]] | os.O_NOFOLLOW | os.O_CLOEXEC
    try:
        descriptor = os.open(path, flags, 0o644)
    except OSError as error:
        if error.errno == errno.ELOOP:
            raise LinkRefused(errno.ELOOP, 'a symbolic link, not followed', str(path)) \
                from None
        raise
    if 'b' in mode:
        return os.fdopen(descriptor, mode)
    return os.fdopen(descriptor, mode, encoding=encoding or 'utf-8')


def refuse_link(path, what: str) -> None:
    """Raise ValueError if `path` is a symbolic link (a file of an output directory)."""
    if os.path.islink(path):
        raise ValueError(f'{what} {shown(os.path.basename(path))} is a symbolic link: a file '
                         'of the output directory is never opened through one')
