"""The system's key: made once, owner-only; tags and signatures that only it verifies."""
import os
import stat

import pytest
from whip_common.movement import Movement
from whip_common.study import TABLE1
from whip_common.system_key import (
    command_tag,
    KEY_BYTES,
    key_path,
    sign_movement,
    signature_problem,
    system_key,
    SystemKeyError,
)

ROW3, ROW6 = Movement.from_params(TABLE1[3]), Movement.from_params(TABLE1[6])


def test_the_key_is_made_once_owner_only_and_read_again(tmp_path):
    path = tmp_path / 'whip' / 'key'
    key = system_key(path)
    assert len(key) == KEY_BYTES and stat.S_IMODE(path.stat().st_mode) == 0o600
    system_key.cache_clear()
    assert system_key(path) == key
    assert [p.name for p in path.parent.iterdir()] == ['key']       # no draft left


def test_a_key_others_may_read_or_a_link_is_refused(tmp_path):
    path = tmp_path / 'key'
    system_key(path)
    path.chmod(0o644)
    with pytest.raises(SystemKeyError, match='chmod 600'):
        system_key.__wrapped__(path)
    link = tmp_path / 'link'
    link.symlink_to(path)
    with pytest.raises(SystemKeyError, match='link'):
        system_key.__wrapped__(link)


def test_the_key_file_follows_the_environment(monkeypatch, tmp_path):
    monkeypatch.setenv('WHIP_KEY_FILE', str(tmp_path / 'k'))
    assert key_path() == tmp_path / 'k'
    monkeypatch.delenv('WHIP_KEY_FILE')
    monkeypatch.setenv('ROS_HOME', str(tmp_path))
    assert key_path() == tmp_path / 'whip' / 'key'


def test_a_tag_changes_with_every_field_and_the_key():
    key, other = os.urandom(KEY_BYTES), os.urandom(KEY_BYTES)
    tag = command_tag(key, 100_000, 7, [1.0, 2.0, 3.0, 4.0])
    assert tag != command_tag(other, 100_000, 7, [1.0, 2.0, 3.0, 4.0])
    assert tag != command_tag(key, 200_000, 7, [1.0, 2.0, 3.0, 4.0])
    assert tag != command_tag(key, 100_000, 8, [1.0, 2.0, 3.0, 4.0])
    assert tag != command_tag(key, 100_000, 7, [1.0, 2.0, 3.0, 4.5])
    assert tag == command_tag(key, 100_000, 7, [1.0, 2.0, 3.0, 4.0])


def test_a_signature_is_refused_from_another_key_replayed_or_stale():
    key, other = os.urandom(KEY_BYTES), os.urandom(KEY_BYTES)
    now = 1_800_000_000 * 10**9
    stamp, signature = sign_movement(key, ROW3, now)
    assert signature_problem(key, ROW3, stamp, signature, (0, b''), now) == ''
    # the same request sent again is taken; a movement it was not made for is not
    assert signature_problem(key, ROW3, stamp, signature, (stamp, signature), now) == ''
    assert 'not signed' in signature_problem(key, ROW6, stamp, signature, (0, b''), now)
    assert 'not signed' in signature_problem(other, ROW3, stamp, signature, (0, b''), now)
    later, later_signature = sign_movement(key, ROW6, now + 1)
    assert 'replayed' in signature_problem(key, ROW3, stamp, signature,
                                           (later, later_signature), now)
    assert 'from this clock' in signature_problem(key, ROW3, stamp, signature, (0, b''),
                                                  now + 61 * 10**9)
