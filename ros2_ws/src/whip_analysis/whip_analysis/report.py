"""Pictures of runs: PNG figures (and a GIF) from an evaluation log or a bag. No ROS."""
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from whip_bag.bag import decode_messages, typestore
from whip_common.output import open_file, refuse_link
from whip_common.study import N_JOINTS
from whip_common.timing import seconds, to_nanoseconds
from whip_controller.arm_model import ArmModel
from whip_search.evaluation_log import read_log

from .analysis import fit_plane, sampled_hand_path
from .plotting import FuncAnimation, PillowWriter, plt


def _seconds(stamp) -> float:
    return seconds(to_nanoseconds(stamp))


@dataclass
class RecordedEpisode:
    """One episode as recorded: whip frames, arm joint angles, the target."""

    frame_times: np.ndarray     # s (simulation time)
    nodes: np.ndarray           # frames x N x 3
    joint_times: np.ndarray
    joints: np.ndarray          # samples x 4
    target: np.ndarray

    @classmethod
    def from_bag(cls, bag) -> 'RecordedEpisode':
        frames, joints, target = [], [], None
        sphere = typestore().types['visualization_msgs/msg/Marker'].SPHERE
        for topic, _, message in decode_messages(bag, ('/whip_state', '/joint_states',
                                                       '/whip_markers')):
            if topic == '/whip_state':
                frames.append((_seconds(message.header.stamp),
                               [(p.x, p.y, p.z) for p in message.nodes]))
            elif topic == '/joint_states':
                joints.append((_seconds(message.header.stamp),
                               list(message.position[:N_JOINTS])))
            elif target is None:
                for marker in message.markers:
                    if marker.type == sphere:             # the target
                        p = marker.pose.position
                        target = np.array([p.x, p.y, p.z])
        if not frames or not joints:
            raise ValueError(f'{bag} has no /whip_state or /joint_states messages')
        frames.sort(key=lambda f: f[0])
        joints.sort(key=lambda j: j[0])
        return cls(np.array([f[0] for f in frames]), np.array([f[1] for f in frames]),
                   np.array([j[0] for j in joints]), np.array([j[1] for j in joints]),
                   target if target is not None else np.full(3, np.nan))

    def closest_frame(self) -> int:
        distances = np.linalg.norm(self.nodes - self.target, axis=2).min(axis=1)
        return int(np.nanargmin(distances)) if np.isfinite(distances).any() else len(distances) - 1

    def arm_points(self, t: float, arm: ArmModel = ArmModel()) -> np.ndarray:
        q = [np.interp(t, self.joint_times, self.joints[:, j]) for j in range(N_JOINTS)]
        return np.array([np.zeros(3), arm.elbow_position(q), arm.hand_position(q)])

    def hand_path(self, duration: float, arm: ArmModel = ArmModel()) -> np.ndarray:
        return sampled_hand_path(self.joint_times, self.joints, duration, arm.hand_position)


def plot_log(log_path, out_png) -> Path:
    """L* against evaluation, as the paper's Figure 2."""
    settings, records = read_log(log_path)
    optimiser = (settings or {}).get('optimiser', 'NLopt GN_DIRECT_L').split()[-1]
    numbers = [r['evaluation'] for r in records]
    values = [r['l_star'] for r in records]
    fig, ax = plt.subplots(figsize=(7, 3.5))
    ax.plot(numbers, values, '.-', lw=0.8, ms=3, label='L* of the evaluation')
    ax.plot(numbers, np.minimum.accumulate(values), 'k-', lw=1.5, label='best so far')
    hits = [n for n, r in zip(numbers, records) if r['hit']]
    if hits:
        ax.axvline(hits[0], color='tab:green', ls='--', label=f'first hit (evaluation {hits[0]})')
    ax.set(xlabel='evaluation', ylabel='L* (m)',
           title=f'{optimiser} search ({Path(log_path).name})')
    ax.legend()
    return _save(fig, out_png)


def _set_equal_3d(ax, points):
    centre = (points.max(axis=0) + points.min(axis=0)) / 2
    half = (points.max(axis=0) - points.min(axis=0)).max() / 2 + 0.05
    ax.set(xlim=(centre[0] - half, centre[0] + half), ylim=(centre[1] - half, centre[1] + half),
           zlim=(centre[2] - half, centre[2] + half), xlabel='x (m)', ylabel='y (m)',
           zlabel='z (m)')


def _draw_frame(ax, episode, index, alpha, label=None):
    t = episode.frame_times[index]
    arm = episode.arm_points(t)
    whip = np.vstack([arm[-1:], episode.nodes[index]])
    ax.plot(*arm.T, 'k-o', lw=3, ms=4, alpha=alpha, label=label)
    ax.plot(*whip.T, '-', color='tab:purple', lw=1, alpha=alpha)
    ax.scatter(*episode.nodes[index].T, color='tab:purple', s=6, alpha=alpha)


def plot_snapshots(episode: RecordedEpisode, out_png) -> Path:
    """Arm and whip at the start, at the closest approach (the hit) and between (Figure 3)."""
    closest = episode.closest_frame()
    frames = [0, closest // 2, closest]
    fig = plt.figure(figsize=(6, 6))
    ax = fig.add_subplot(projection='3d')
    names = ('start', 'between', 'closest approach')
    for alpha, index, name in zip((0.3, 0.6, 1.0), frames, names):
        _draw_frame(ax, episode, index, alpha,
                    label=f'{name}, t = {episode.frame_times[index]:.3f} s')
    ax.scatter(*episode.target, color='tab:blue', s=80, label='target')
    ax.set_title('arm and whip: paler is earlier')
    _set_equal_3d(ax, np.vstack([episode.nodes[frames].reshape(-1, 3), episode.target[None],
                                 [[0, 0, 0]]]))
    ax.legend()
    return _save(fig, out_png)


def plot_hand_path(episode: RecordedEpisode, duration: float, out_png) -> Path:
    """Return the hand path over 0..D at 60 Hz with its best-fit plane (Figure 5 style)."""
    path = episode.hand_path(duration)
    centroid, normal, psd = fit_plane(path)
    fig = plt.figure(figsize=(6, 6))
    ax = fig.add_subplot(projection='3d')
    ax.plot(*path.T, 'k.-', ms=3, label='hand path (60 Hz, 0..D)')
    u = np.cross(normal, [0.0, 0.0, 1.0] if abs(normal[2]) < 0.9 else [1.0, 0.0, 0.0])
    u /= np.linalg.norm(u)
    v = np.cross(normal, u)
    extent = np.abs((path - centroid) @ np.column_stack([u, v])).max(axis=0) + 0.05
    a, b = np.meshgrid(np.linspace(-extent[0], extent[0], 2),
                       np.linspace(-extent[1], extent[1], 2))
    plane = centroid + a[..., None] * u + b[..., None] * v
    ax.plot_surface(plane[..., 0], plane[..., 1], plane[..., 2], alpha=0.25, color='tab:orange')
    ax.scatter(*centroid, marker='D', color='tab:red', label='centroid')
    ax.quiver(*centroid, *(0.3 * normal), color='tab:red', label='normal')
    ax.scatter(0, 0, 0, marker='s', color='k', label='shoulder')
    ax.set_title(f'best-fit plane: planar surface deviation (RMS distance of the\n'
                 f"hand path to the plane, the paper's PSD) = {psd * 100:.1f} cm")
    _set_equal_3d(ax, np.vstack([path, [[0, 0, 0]]]))
    ax.legend(loc='upper left', fontsize=8)
    return _save(fig, out_png)


def animate(episode: RecordedEpisode, out_gif, fps: int = 30) -> Path:
    """
    Return a GIF of the throw at real time (matplotlib), up to the closest approach.

    GIF players show at most ~50 frames a second, so the whip_state frames (at the
    viewing rate, 60 Hz) are thinned to `fps` to play at the speed of the simulation.
    """
    last = episode.closest_frame()
    rate = 1.0 / float(np.median(np.diff(episode.frame_times))) if last else fps
    stride = max(1, round(rate / fps))
    fig = plt.figure(figsize=(5, 5))
    ax = fig.add_subplot(projection='3d')
    bounds = np.vstack([episode.nodes[:last + 1].reshape(-1, 3), episode.target[None],
                        [[0, 0, 0]]])

    def draw(index):
        ax.cla()
        _draw_frame(ax, episode, index, 1.0)
        ax.scatter(*episode.target, color='tab:blue', s=80)
        _set_equal_3d(ax, bounds)
        ax.locator_params(nbins=4)                 # fewer ticks: they overlapped
        ax.set_title(f't = {episode.frame_times[index]:.3f} s (real time)')

    movie = FuncAnimation(fig, draw, frames=range(0, last + 1, stride))
    out_gif = Path(out_gif)
    out_gif.parent.mkdir(parents=True, exist_ok=True)
    refuse_link(out_gif, 'video')                  # Pillow opens it by name
    movie.save(out_gif, writer=PillowWriter(fps=rate / stride))
    plt.close(fig)
    return out_gif


def _save(fig, out_png) -> Path:
    out_png = Path(out_png)
    out_png.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    with open_file(out_png, 'wb') as out:
        fig.savefig(out, dpi=110, format='png')
    plt.close(fig)
    return out_png


def report(path, out_dir, duration: float = None, video: bool = False) -> list:
    """
    Every figure that `path` (an evaluation log or a bag directory) allows.

    With `video`, a bag also gives MP4s rendered by MuJoCo (real time and slowed down) and
    a PNG of the last frame (see video.py).
    """
    path, out_dir = Path(path), Path(out_dir)
    if path.suffix == '.jsonl':
        return [plot_log(path, out_dir / f'{path.stem}-search.png')]
    episode = RecordedEpisode.from_bag(path)
    figures = [plot_snapshots(episode, out_dir / f'{path.name}-snapshots.png')]
    closest_time = episode.frame_times[episode.closest_frame()]
    figures.append(plot_hand_path(episode, duration or closest_time,
                                  out_dir / f'{path.name}-hand-path.png'))
    figures.append(animate(episode, out_dir / f'{path.name}-throw.gif'))
    if video:
        from .video import write_videos
        figures += write_videos(episode, out_dir, path.name)
    return figures
