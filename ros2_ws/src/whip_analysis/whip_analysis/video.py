"""
Rendered video of a recorded throw: MuJoCo's own renderer, offscreen, to MP4.

The bag holds the arm's joint angles (every control tick) and the whip's node centres (at
the viewing rate), not the whip's joint angles, so each frame poses the arm from the
joint states and draws the whip from its recorded node centres as spheres and links.
Rendering is headless through OSMesa (Debian's libosmesa6), with MuJoCo's own render
context on a GL context made here: `mujoco.Renderer` needs the GL backend chosen when MuJoCo
is imported (MUJOCO_GL), which costs every process that imports MuJoCo (each node, each
`whip` command) about 0.3 s, and scripts/env.sh sets MUJOCO_GL=disable. Frames are written
with imageio-ffmpeg. No ROS.
"""
from contextlib import contextmanager
from pathlib import Path

import imageio_ffmpeg
import mujoco
import numpy as np
from whip_common.study import N_JOINTS
from whip_sim.model import build_mjcf

WIDTH, HEIGHT = 640, 480
MAX_GEOMS = 10_000           # the scene's room: the model's geoms and the whip's drawn ones
FLOOR_Z = -2.45              # m: just below the hanging whip's tip (-2.385)
SLOW_FACTOR = 4              # the slowed-down video plays at 1/4 of real time
WHIP_RGBA = np.array([0.55, 0.2, 0.8, 1.0], dtype=np.float32)
LINK_RGBA = np.array([0.4, 0.3, 0.6, 1.0], dtype=np.float32)


class RenderError(RuntimeError):
    """MuJoCo's offscreen renderer cannot start here (no OSMesa or EGL)."""


def scene_model() -> mujoco.MjModel:
    """
    Return the study's model with a sky, a floor and a light to see it against.

    Visual only: the episode is not simulated here, only posed from the recording.
    """
    spec = mujoco.MjSpec.from_string(build_mjcf())
    spec.add_texture(name='sky', type=mujoco.mjtTexture.mjTEXTURE_SKYBOX,
                     builtin=mujoco.mjtBuiltin.mjBUILTIN_GRADIENT, rgb1=[0.95, 0.95, 1.0],
                     rgb2=[0.6, 0.7, 0.85], width=256, height=256)
    spec.add_texture(name='grid', type=mujoco.mjtTexture.mjTEXTURE_2D,
                     builtin=mujoco.mjtBuiltin.mjBUILTIN_CHECKER, rgb1=[0.85, 0.85, 0.85],
                     rgb2=[0.72, 0.72, 0.72], width=256, height=256)
    floor = spec.add_material(name='floor')
    floor.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = 'grid'
    floor.texrepeat = [8, 8]
    spec.worldbody.add_geom(name='floor', type=mujoco.mjtGeom.mjGEOM_PLANE, size=[4, 4, 0.1],
                            pos=[0, 0, FLOOR_Z], material='floor', contype=0, conaffinity=0)
    spec.worldbody.add_light(name='sun', pos=[0, 0, 4], dir=[0, 0, -1],
                             type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL,
                             diffuse=[0.7, 0.7, 0.7])
    return spec.compile()


def _camera(episode) -> mujoco.MjvCamera:
    """Return a fixed camera framing the shoulder, the whip's sweep and the target."""
    camera = mujoco.MjvCamera()
    points = np.vstack([episode.nodes.reshape(-1, 3), episode.target[None], [[0.0, 0, 0]]])
    points = points[np.isfinite(points).all(axis=1)]
    low, high = points.min(axis=0), points.max(axis=0)
    camera.lookat[:] = (low + high) / 2
    camera.distance = 1.3 * float(np.linalg.norm(high - low)) + 0.5
    camera.azimuth, camera.elevation = -60.0, -12.0
    return camera


def _add_whip(scene, nodes, hand, radius):
    """Spheres at the recorded node centres and links between them, into the scene."""
    points = np.vstack([hand[None], nodes])
    for a, b in zip(points[:-1], points[1:]):
        if scene.ngeom >= scene.maxgeom:
            return
        geom = scene.geoms[scene.ngeom]
        mujoco.mjv_initGeom(geom, mujoco.mjtGeom.mjGEOM_CAPSULE, np.zeros(3), np.zeros(3),
                            np.eye(3).ravel(), LINK_RGBA)
        mujoco.mjv_connector(geom, mujoco.mjtGeom.mjGEOM_CAPSULE, 0.004, a, b)
        scene.ngeom += 1
    for centre in nodes:
        if scene.ngeom >= scene.maxgeom:
            return
        mujoco.mjv_initGeom(scene.geoms[scene.ngeom], mujoco.mjtGeom.mjGEOM_SPHERE,
                            np.array([radius, 0, 0]), centre, np.eye(3).ravel(), WHIP_RGBA)
        scene.ngeom += 1


def render_frames(episode, last: int = None):
    """RGB frames (HEIGHT x WIDTH x 3) of the episode's whip frames, up to `last`."""
    model = scene_model()
    data = mujoco.MjData(model)
    whip = [i for i in range(model.ngeom) if model.geom(i).name.startswith('whip_')]
    model.geom_rgba[whip, 3] = 0.0                  # drawn from the recording instead
    target = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, 'target')
    if np.isfinite(episode.target).all():
        model.geom_pos[target] = episode.target
    radius = float(model.geom_size[whip[1]][0])
    hand = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, 'hand')
    camera = _camera(episode)
    scene, option = mujoco.MjvScene(model, maxgeom=MAX_GEOMS), mujoco.MjvOption()
    viewport = mujoco.MjrRect(0, 0, WIDTH, HEIGHT)
    pixels = np.empty((HEIGHT, WIDTH, 3), np.uint8)
    with _offscreen(model) as context:
        for index in range(len(episode.frame_times) if last is None else last + 1):
            t = episode.frame_times[index]
            data.qpos[:N_JOINTS] = [np.interp(t, episode.joint_times, episode.joints[:, j])
                                    for j in range(N_JOINTS)]
            mujoco.mj_kinematics(model, data)
            mujoco.mjv_updateScene(model, data, option, None, camera,
                                   mujoco.mjtCatBit.mjCAT_ALL, scene)
            _add_whip(scene, episode.nodes[index], data.site_xpos[hand], radius)
            mujoco.mjr_render(viewport, scene, context)
            mujoco.mjr_readPixels(pixels, None, viewport, context)
            yield np.flipud(pixels).copy()            # OpenGL's rows run bottom to top


@contextmanager
def _offscreen(model):
    """Yield MuJoCo's render context for `model`, drawing offscreen on an OSMesa GL context."""
    try:
        from mujoco.osmesa import GLContext
        gl = GLContext(WIDTH, HEIGHT)
        gl.make_current()
        context = mujoco.MjrContext(model, mujoco.mjtFontScale.mjFONTSCALE_150)
    except Exception as error:                      # no OSMesa: say how to get it
        raise RenderError(f'MuJoCo cannot render offscreen here ({error}): install '
                          'libosmesa6 (make setup does)') from None
    try:
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN, context)
        yield context
    finally:
        context.free()
        gl.free()


def write_videos(episode, out_dir, stem: str) -> list:
    """Two MP4s of the throw up to its closest approach: real time and 1/SLOW_FACTOR."""
    frames = list(render_frames(episode, episode.closest_frame()))
    if len(frames) < 2:
        raise ValueError('the bag has fewer than two whip frames: nothing to animate')
    rate = 1.0 / float(np.median(np.diff(episode.frame_times)))      # the viewing rate
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    written = []
    for suffix, fps in (('', rate), (f'-slow{SLOW_FACTOR}x', rate / SLOW_FACTOR)):
        path = out_dir / f'{stem}-throw{suffix}.mp4'
        writer = imageio_ffmpeg.write_frames(str(path), (WIDTH, HEIGHT), fps=fps,
                                             macro_block_size=16, quality=7)
        writer.send(None)
        for frame in frames:
            writer.send(np.ascontiguousarray(frame))
        writer.close()
        written.append(path)
    frame_png = out_dir / f'{stem}-frame.png'
    _save_png(frames[-1], frame_png)
    written.append(frame_png)
    return written


def _save_png(frame, path) -> None:
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    plt.imsave(path, frame)
