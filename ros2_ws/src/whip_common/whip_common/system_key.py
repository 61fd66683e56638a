"""
The system's key: a secret that its own processes share and a peer on the domain has not.

SROS2 cannot run on the PyPI install (its Fast DDS has no security plugins), so the two
things that decide an episode's result carry a keyed digest (BLAKE2s, a MAC with a key):
- every torque command's `tag`, over the stamp it answers, the movement id and the
  efforts: the plant takes no command it cannot verify, so a peer that copies a command's
  movement id (it is in the traffic) or takes the controller's node name still cannot
  write one the plant applies;
- every `set_movement` request's `signature`, over its stamp and the movement's numbers:
  the controller follows no movement it cannot verify, and none whose stamp is not newer
  than the last one it took (a replayed request) or more than SIGNATURE_WINDOW_S from its
  wall clock (one replayed after a restart).

The key is KEY_BYTES random bytes in a file only its owner may read: WHIP_KEY_FILE, else
$ROS_HOME/whip/key, else ~/.ros/whip/key, made by the first process that needs it. Every
process of the same user on the host shares it with nothing to set up; processes on other
hosts or in containers share it by pointing WHIP_KEY_FILE at one copy (docker/compose.yaml
puts it in the runs/ volume). What it does not cover: docs/faults.md.
"""
import errno
from functools import lru_cache
import hashlib
import hmac
import os
from pathlib import Path
import struct
import time

KEY_FILE_ENV = 'WHIP_KEY_FILE'
KEY_BYTES = 32
TAG_BYTES = 4                   # a command's tag: the message's uint32
SIGNATURE_BYTES = 16            # a set_movement request's signature
SIGNATURE_WINDOW_S = 60.0       # how far a request's stamp may be from the wall clock


class SystemKeyError(Exception):
    """The system's key cannot be read or made (the reason names the file)."""


def key_path() -> Path:
    """Return where the system's key is kept."""
    if os.environ.get(KEY_FILE_ENV):
        return Path(os.environ[KEY_FILE_ENV])
    home = os.environ.get('ROS_HOME') or os.path.join(os.path.expanduser('~'), '.ros')
    return Path(home) / 'whip' / 'key'


@lru_cache(maxsize=None)
def system_key(path: Path = None) -> bytes:
    """Return the key at `path` (key_path()), making it (owner-only) if there is none."""
    path = Path(path or key_path())
    try:
        try:
            return _read(path)
        except FileNotFoundError:
            _make(path)
            return _read(path)
    except OSError as error:
        why = 'a link, not followed' if error.errno == errno.ELOOP else error.strerror
        raise SystemKeyError(f"the system's key {path}: {why or error}") from None


def _make(path: Path) -> None:
    path.parent.mkdir(parents=True, exist_ok=True, mode=0o700)
    draft = path.with_name(f'.{path.name}.{os.getpid()}')
    descriptor = os.open(draft, os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW, 0o600)
    with os.fdopen(descriptor, 'wb') as out:
        out.write(os.urandom(KEY_BYTES).hex().encode() + b'\n')
    try:
        os.link(draft, path)            # the first process to get here makes the key
    except FileExistsError:
        pass
    finally:
        os.unlink(draft)


def _read(path: Path) -> bytes:
    descriptor = os.open(path, os.O_RDONLY | os.O_NOFOLLOW)
    with os.fdopen(descriptor, 'rb') as handle:
        if os.fstat(handle.fileno()).st_mode & 0o077:
            raise SystemKeyError(f"the system's key {path} may be read by others than its "
                                 'owner (chmod 600 it)')
        text = handle.read().strip()
    try:
        key = bytes.fromhex(text.decode())
    except ValueError:
        key = b''
    if len(key) != KEY_BYTES:
        raise SystemKeyError(f"the system's key {path} is not {KEY_BYTES} bytes in hex")
    return key


def command_tag(key: bytes, stamp_ns: int, movement_id: int, effort) -> int:
    """Return the tag of a torque command: a keyed digest of what it says."""
    data = struct.pack(f'<qI{len(effort)}d', stamp_ns, movement_id, *effort)
    return int.from_bytes(hashlib.blake2s(data, key=key, digest_size=TAG_BYTES).digest(),
                          'little')


def movement_signature(key: bytes, stamp_ns: int, numbers, parts: tuple) -> bytes:
    """Return the signature of a set_movement request: its stamp, the movement's numbers."""
    data = struct.pack(f'<q{len(parts)}q{len(numbers)}d', stamp_ns, *parts, *numbers)
    return hashlib.blake2s(data, key=key, digest_size=SIGNATURE_BYTES).digest()


def sign_movement(key: bytes, movement, now_ns: int = None) -> tuple:
    """Return (stamp_ns, signature) for a set_movement request of `movement`."""
    stamp_ns = now_ns if now_ns is not None else time.time_ns()
    return stamp_ns, movement_signature(key, stamp_ns, movement.numbers, _shape(movement))


def signature_problem(key: bytes, movement, stamp_ns: int, signature: bytes, last: tuple,
                      now_ns: int = None) -> str:
    """
    Return why a set_movement request is refused ('' if the system's own, and fresh).

    `last` is (stamp_ns, signature) of the last request taken: a request must be newer,
    or that one sent again (a client resends an unanswered call).
    """
    signature = bytes(signature)
    expected = movement_signature(key, stamp_ns, movement.numbers, _shape(movement))
    if not hmac.compare_digest(signature, expected):
        return "it is not signed with the system's key (a peer's, or another key file's)"
    if stamp_ns < last[0] or (stamp_ns == last[0] and signature != last[1]):
        return 'its stamp is older than the last movement taken (a request replayed)'
    now_ns = now_ns if now_ns is not None else time.time_ns()
    if abs(now_ns - stamp_ns) > SIGNATURE_WINDOW_S * 1e9:
        return (f'its stamp is more than {SIGNATURE_WINDOW_S:g} s from this clock (a request '
                "replayed, or the hosts' clocks apart)")
    return ''


def _shape(movement) -> tuple:
    return (len(movement.later), len(movement.stiffness_scale))
