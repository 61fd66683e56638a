"""The motion capture model: rate, markers, noise, dropouts, blur, seeded draws."""
import numpy as np
import pytest
from whip_common.timing import Shutter
from whip_mocap.capture import Capture, CaptureSettings, MarkerFrames, MotionCapture

FEED_NS = 1_000_000          # whip states at 1 kHz of plant time


def states(count: int, speed: float = 0.0):
    """(stamps, nodes) of a whip moving along x at `speed` m/s, 25 nodes 0.072 m apart."""
    stamps = [k * FEED_NS for k in range(1, count + 1)]
    base = np.stack([np.linspace(0.0, 1.8, 25), np.zeros(25), np.zeros(25)], axis=1)
    nodes = [base + [speed * s * 1e-9, 0.0, 0.0] for s in stamps]
    return stamps, nodes


def test_frames_come_at_the_camera_rate_from_the_first_state_at_or_after_each_instant():
    frames = MotionCapture(CaptureSettings(rate=240.0)).frames(*states(1000))
    gaps = np.diff(frames.stamps_ns)
    assert len(frames.stamps_ns) == 241 and set(gaps) <= {4_000_000, 5_000_000}   # 0..1 s
    assert frames.positions.shape == (241, 7, 3)          # the default 7 markers


@pytest.mark.parametrize('rate', [240.0, 100.0, 1000.0])
def test_a_feed_of_only_the_states_the_camera_takes_gives_the_same_frames(rate):
    # the plant's camera_rate: it sends the states a Shutter at the camera's rate takes
    stamps, nodes = states(2000, speed=3.0)
    shutter = Shutter(rate)
    taken = [k for k, stamp in enumerate(stamps) if shutter.takes(stamp)]
    camera = MotionCapture(CaptureSettings(rate=rate))
    whole = camera.frames(stamps, nodes)
    fed = camera.frames([stamps[k] for k in taken], [nodes[k] for k in taken])
    assert fed.stamps_ns == whole.stamps_ns and shutter.unseen == 0
    np.testing.assert_array_equal(fed.positions, whole.positions)


def test_a_feed_sparser_than_the_camera_leaves_frame_instants_unseen():
    capture = Capture(MotionCapture(CaptureSettings(rate=240.0)))
    for stamp, state in zip(*states(100)):
        if stamp % 10_000_000 == 0:                       # 100 Hz
            capture.add(stamp, state)
    assert capture.unseen > 0


def test_noise_dropouts_and_blur_are_those_asked_for():
    still = MotionCapture(CaptureSettings(noise_m=0.001, dropout=0.1, seed=3))
    frames = still.frames(*states(4000))
    seen = ~np.isnan(frames.positions[..., 0])
    assert 0.08 < 1 - seen.mean() < 0.12                  # dropouts
    truth = states(1)[1][0][np.asarray(frames.marker_nodes) - 1]
    error = (frames.positions - truth)[seen]
    assert 0.0009 < error.std() < 0.0011                  # noise per coordinate
    fast = MotionCapture(CaptureSettings(dropout=0.0, max_marker_speed=15.0))
    assert np.isnan(fast.frames(*states(100, speed=20.0)).positions[1:]).all()
    assert not np.isnan(fast.frames(*states(100, speed=10.0)).positions).any()


def test_the_draws_follow_the_seed_and_the_throw_not_the_call():
    camera = MotionCapture(CaptureSettings(seed=5))
    a, b = camera.frames(*states(300)), camera.frames(*states(300))
    assert np.array_equal(a.positions, b.positions, equal_nan=True)
    other = MotionCapture(CaptureSettings(seed=6)).frames(*states(300))
    assert not np.array_equal(a.positions, other.positions, equal_nan=True)


def test_frames_survive_the_log_with_their_gaps():
    frames = MotionCapture(CaptureSettings(dropout=0.3)).frames(*states(200))
    again = MarkerFrames.from_dict(frames.as_dict())
    assert again.stamps_ns == frames.stamps_ns and again.marker_nodes == frames.marker_nodes
    assert np.array_equal(again.positions, frames.positions, equal_nan=True)


@pytest.mark.parametrize('settings, words', [
    (CaptureSettings(marker_nodes=(1, 1)), 'distinct'),
    (CaptureSettings(marker_nodes=(26,)), 'distinct'),
    (CaptureSettings(rate=2000.0), 'rate'),
    (CaptureSettings(dropout=1.0), 'dropout'),
])
def test_bad_settings_are_refused_naming_them(settings, words):
    with pytest.raises(ValueError, match=words):
        settings.check()
