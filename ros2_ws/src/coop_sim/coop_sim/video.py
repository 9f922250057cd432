"""The video of a run: offscreen MuJoCo renders of its saved states from a camera that follows the object, the sim
time and the leader's command overlaid, encoded as H.264 in an MP4 file (the ffmpeg inside the ``imageio-ffmpeg``
wheel).

Nothing here runs during a run: the states come afterwards from what the run saved, so rendering never slows
the control loop. :func:`frames_from_timeseries` takes the sim's ``timeseries.npz`` (``frame_t``, ``frame_qpos``:
the whole MuJoCo state at :data:`VIDEO_FRAME_RATE_HZ` of sim time, and ``commanded_velocity``);
:func:`frames_from_recording` rebuilds the same states from an MCAP recording alone (each robot's
``joint_states`` and ``odom``, and ``/object/pose``, put back into the MuJoCo model of the scenario the recording
carries as its ``scenario.yaml`` attachment). :func:`write_video` renders and encodes either.

Rendering is on the CPU here (Mesa llvmpipe through ``MUJOCO_GL=egl``) and bound by the two G1s' 580k mesh
triangles more than by the resolution (measured: 70-80 ms of CPU per frame at 426x240 and at 640x360, about
50 ms of it for the meshes whatever the size); shadows and multisampling, each about halving the frame rate, are
off in the video and on in the snapshots figure (:mod:`coop_sim.plots`).
"""

from __future__ import annotations

import dataclasses
import math
import os
import pathlib
import time
from collections.abc import Callable, Iterable, Iterator, Sequence

import numpy as np

from coop_control.rotations import matrix_from_quat_xyzw, yaw_of_quat_wxyz
from coop_sim.scenario import SCENARIO_ATTACHMENT, Scenario, ScenarioError, parse_scenario

VIDEO_FRAME_RATE_HZ = 25.0               # frames per second of sim time (the run saves its state at this rate)
RUN_VIDEO = 'run.mp4'                    # the video's name in a run directory
VIDEO_SIZE = (640, 360)                  # width, height (pixels)
CAMERA_DISTANCE_M = 2.9
CAMERA_ELEVATION_DEG = -20.0
CAMERA_AZIMUTH_FROM_OBJECT_DEG = -60.0   # from the object's x axis: behind the follower's left shoulder
CAMERA_HEIGHT_BELOW_OBJECT_M = 0.2       # the camera looks at the robots' middle, a little below the object
CAMERA_SMOOTHING_S = 1.0                 # the camera follows the object's pose averaged over this window


@dataclasses.dataclass(frozen=True)
class RunFrames:
    """What a video shows: the world's whole state ``qpos`` (MuJoCo order) at sim times ``t_s``, the leader's
    command at each (the commanded object twist: vx, vy in the object frame, yaw rate) and a title."""

    t_s: np.ndarray
    qpos: np.ndarray
    command: np.ndarray
    title: str = ''
    command_label: str = 'leader command'

    @property
    def frame_rate_hz(self) -> float:
        return float(round(1.0 / np.median(np.diff(self.t_s)), 3)) if len(self.t_s) > 1 else VIDEO_FRAME_RATE_HZ


@dataclasses.dataclass(frozen=True)
class VideoStats:
    """A written video: frames, frame rate, size and how long rendering and encoding took (wall clock, and the CPU
    time of this process: the renderer's threads, not the encoder's process)."""

    path: pathlib.Path
    frames: int
    frame_rate_hz: float
    size: tuple[int, int]
    wall_s: float
    cpu_s: float = float('nan')

    @property
    def duration_s(self) -> float:
        return self.frames / self.frame_rate_hz

    def text(self) -> str:
        return (f'{self.path} ({self.frames} frames, {self.duration_s:.2f} s at {self.frame_rate_hz:g} fps, '
                f'{self.size[0]}x{self.size[1]}; rendered in {self.wall_s:.0f} s, '
                f'{self.frames / max(self.wall_s, 1e-9):.1f} frames/s, {self.cpu_s / max(self.frames, 1):.3f} CPU s '
                'per frame)')


def parse_size(text: str) -> tuple[int, int]:
    """``'640x360'`` -> (640, 360); even sizes of 16 to 3840 pixels (H.264 in yuv420p needs even sizes)."""
    try:
        w, h = (int(v) for v in text.lower().split('x'))
    except ValueError:
        raise ValueError(f'a size is WIDTHxHEIGHT, such as 640x360, got {text!r}') from None
    if not (16 <= w <= 3840 and 16 <= h <= 3840 and w % 2 == 0 and h % 2 == 0):
        raise ValueError(f'width and height must be even numbers of 16 to 3840 pixels, got {text!r}')
    return w, h


def add_video_arguments(parser) -> None:
    """``--video`` and ``--video-size`` of the run scripts (see :func:`write_run_video`)."""
    import argparse

    def size(text: str) -> tuple[int, int]:
        try:
            return parse_size(text)
        except ValueError as exc:
            raise argparse.ArgumentTypeError(str(exc)) from None

    parser.add_argument('--video', action='store_true',
                        help=f'also write DIR/{RUN_VIDEO} (H.264, {VIDEO_FRAME_RATE_HZ:g} fps of sim time, a camera '
                             'following the object), rendered after the run')
    parser.add_argument('--video-size', type=size, default=VIDEO_SIZE, metavar='WxH',
                        help=f'video size (default {VIDEO_SIZE[0]}x{VIDEO_SIZE[1]})')


def command_label(scenario: Scenario) -> str:
    return 'human leader command' if scenario.leader.kind == 'human' else 'leader command'


# ----------------------------------------------------------------------------------------------------- the states


def frames_from_timeseries(npz, scenario: Scenario) -> RunFrames:
    """The frames a run saved (``timeseries.npz`` path or mapping); the command is the run's
    ``commanded_velocity`` at each frame's tick. ValueError for a time series without frames."""
    d = np.load(npz) if isinstance(npz, str | pathlib.Path) else npz
    if 'frame_qpos' not in d or not len(d['frame_qpos']):
        raise ValueError('the time series has no video frames (frame_qpos)')
    t_frames = np.asarray(d['frame_t'], dtype=float)
    t = np.asarray(d['t'], dtype=float)
    commanded = np.asarray(d['commanded_velocity'], dtype=float).reshape(-1, 3)
    if len(commanded) and len(t) == len(commanded):
        index = np.clip(np.searchsorted(t, t_frames - 1e-6), 0, len(t) - 1)
        command = commanded[index]
    else:
        command = np.array([scenario.velocity_at(ti) for ti in t_frames]).reshape(-1, 3)
    return RunFrames(t_frames, np.asarray(d['frame_qpos'], dtype=float), command, scenario.name,
                     command_label(scenario))


def scenario_of_recording(path: pathlib.Path, salvage: bool = False) -> Scenario:
    """The scenario a recording carries (its ``scenario.yaml`` attachment, written by ``run_scenario``).

    Raises :class:`coop_ros.mcap_io.McapReadError` for an unreadable file, :class:`ScenarioError` when the
    recording has no scenario or a bad one."""
    import yaml

    from coop_ros import mcap_io

    data = mcap_io.read_attachments(path, salvage=salvage).get(SCENARIO_ATTACHMENT)
    if data is None:
        raise ScenarioError('', f'{path}: the recording carries no {SCENARIO_ATTACHMENT} (give --scenario)')
    try:
        mapping = yaml.safe_load(data.decode('utf-8'))
    except (UnicodeDecodeError, yaml.YAMLError) as exc:
        raise ScenarioError('', f'{path}: its {SCENARIO_ATTACHMENT} is not valid YAML ({exc})') from None
    return parse_scenario(mapping, source=f'{path}:{SCENARIO_ATTACHMENT}')


def _latest_index(stamps_s: np.ndarray, t_s: np.ndarray) -> np.ndarray:
    """For each ``t_s``, the last sample stamped at or before it (the first sample before any)."""
    return np.clip(np.searchsorted(stamps_s, t_s + 1e-6, side='right') - 1, 0, max(len(stamps_s) - 1, 0))


def frames_from_recording(path: pathlib.Path, world, frame_rate_hz: float = VIDEO_FRAME_RATE_HZ,
                          salvage: bool = False) -> RunFrames:
    """The states of a recording at ``frame_rate_hz`` of its sim time (header stamps), in ``world``'s MuJoCo order:
    each agent's ``joint_states`` and ``odom`` (the base pose) and ``/object/pose``, the latest of each at a frame's
    time. The command: a teleoperated leader's ``/leader/cmd_vel`` (zero until the first twist, as the leader node
    does), or a human leader's ``/human/cmd_vel`` once one arrived; else the scenario's profile.

    Raises :class:`coop_ros.mcap_io.McapReadError` for an unreadable file, ValueError for one without the topics."""
    from coop_ros import mcap_io
    from coop_ros.conversions import JointOrder, odometry_arrays

    scenario = world.scenario
    stamped = {f'/{a}/{n}' for a in world.agents for n in ('joint_states', 'odom')} | {'/object/pose'}
    twists = ('/leader/cmd_vel', '/human/cmd_vel')
    rows: dict[str, list[tuple[float, np.ndarray]]] = {t: [] for t in (*stamped, *twists)}
    orders = {a: JointOrder(world.robots[a].joint_names) for a in world.agents}
    info = mcap_io.ScanResult(str(path), os.path.getsize(path))
    for raw in mcap_io.iter_raw_messages(path, (*stamped, *twists), salvage=salvage, info=info):
        msg = mcap_io.deserialize(raw)
        topic = raw.topic
        if topic in twists:
            rows[topic].append((raw.log_time_ns * 1e-9, np.array([msg.linear.x, msg.linear.y, msg.angular.z])))
            continue
        t = msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec
        if topic.endswith('/joint_states'):
            q = orders[topic.split('/')[1]].joint_state_arrays(msg)
            value = None if q is None else q[0]
        elif topic.endswith('/odom'):
            odom = odometry_arrays(msg)
            value = None if odom is None else np.concatenate([odom[0], odom[1]])
        else:
            p, o = msg.pose.position, msg.pose.orientation
            value = np.array([p.x, p.y, p.z, o.w, o.x, o.y, o.z])
        if value is not None:
            rows[topic].append((t, value))
    missing = sorted(t for t in stamped if not rows[t])
    if missing:
        raise ValueError(f'{path}: no messages on {", ".join(missing)} (not a recording of this scenario\'s run?)')
    series = {}
    for topic in stamped:
        ordered = sorted(rows[topic], key=lambda r: r[0])
        series[topic] = (np.array([r[0] for r in ordered]), np.array([r[1] for r in ordered]))
    end_s = min(s[0][-1] for s in series.values())
    t_frames = np.arange(int(math.floor(end_s * frame_rate_hz + 1e-6)) + 1) / frame_rate_hz
    qpos = np.tile(world.data.qpos.copy(), (len(t_frames), 1))
    for a in world.agents:
        robot = world.robots[a]
        stamps, q = series[f'/{a}/joint_states']
        qpos[:, robot.qpos_adr] = q[_latest_index(stamps, t_frames)]
        stamps, base = series[f'/{a}/odom']
        qpos[:, robot.root_qpos:robot.root_qpos + 7] = base[_latest_index(stamps, t_frames)]
    stamps, pose = series['/object/pose']
    adr = object_qpos_adr(world)
    qpos[:, adr:adr + 7] = pose[_latest_index(stamps, t_frames)]
    command = np.array([scenario.velocity_at(t) for t in t_frames]).reshape(-1, 3)
    for topic in twists:
        teleop_leader = topic == '/leader/cmd_vel' and topic in info.topics
        if rows[topic] or teleop_leader:
            stamps = np.array([r[0] for r in rows[topic]])
            values = np.array([r[1] for r in rows[topic]]).reshape(-1, 3)
            arrived = (np.searchsorted(stamps, t_frames + 1e-6, side='right') > 0) if len(stamps) else \
                np.zeros(len(t_frames), dtype=bool)
            if teleop_leader:
                command[:] = 0.0
            if len(stamps):
                command[arrived] = values[_latest_index(stamps, t_frames)][arrived]
    return RunFrames(t_frames, qpos, command, scenario.name, command_label(scenario))


# ----------------------------------------------------------------------------------------------------- the camera


def object_qpos_adr(world) -> int:
    """Where the object's free joint (position, quaternion wxyz) starts in ``qpos``."""
    import mujoco

    joint = mujoco.mj_name2id(world.model, mujoco.mjtObj.mjOBJ_JOINT, 'object_root')
    return int(world.model.jnt_qposadr[joint])


def object_poses(world, qpos: np.ndarray) -> np.ndarray:
    """(x, y, z, yaw) of the object in each row of ``qpos``."""
    adr = object_qpos_adr(world)
    q = np.asarray(qpos)[:, adr:adr + 7]
    return np.array([[r[0], r[1], r[2], yaw_of_quat_wxyz(*r[3:7])] for r in q]).reshape(-1, 4)


def _window_mean(t_s: np.ndarray, x: np.ndarray, window_s: float) -> np.ndarray:
    """The mean of ``x`` over the samples within ``window_s / 2`` of each sample's time (centred)."""
    csum = np.concatenate([np.zeros((1, x.shape[1])), np.cumsum(x, axis=0)])
    lo = np.searchsorted(t_s, t_s - 0.5 * window_s, side='left')
    hi = np.searchsorted(t_s, t_s + 0.5 * window_s, side='right')
    return (csum[hi] - csum[lo]) / (hi - lo)[:, None]


def follow_camera_track(t_s: np.ndarray, poses: np.ndarray, window_s: float = CAMERA_SMOOTHING_S
                        ) -> tuple[np.ndarray, np.ndarray]:
    """(look-at points (n, 3), azimuths in degrees (n,)) of a camera that follows the object: it looks at the
    object's position and turns with its yaw, both averaged over ``window_s`` (the gait sway is not followed),
    from :data:`CAMERA_AZIMUTH_FROM_OBJECT_DEG` off the object's x axis."""
    t_s = np.asarray(t_s, dtype=float)
    poses = np.asarray(poses, dtype=float)
    smooth = _window_mean(t_s, np.column_stack([poses[:, :3], np.unwrap(poses[:, 3])]), window_s)
    lookat = smooth[:, :3] - np.array([0.0, 0.0, CAMERA_HEIGHT_BELOW_OBJECT_M])
    return lookat, np.degrees(smooth[:, 3]) + CAMERA_AZIMUTH_FROM_OBJECT_DEG


def free_camera(lookat: Sequence[float], distance_m: float, azimuth_deg: float, elevation_deg: float):
    import mujoco

    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    cam.lookat[:] = lookat
    cam.distance, cam.azimuth, cam.elevation = distance_m, azimuth_deg, elevation_deg
    return cam


def follow_cameras(world, t_s: np.ndarray, qpos: np.ndarray) -> list:
    """One ``mujoco.MjvCamera`` per state: the camera following the object (:func:`follow_camera_track`)."""
    lookat, azimuth = follow_camera_track(t_s, object_poses(world, qpos))
    return [free_camera(p, CAMERA_DISTANCE_M, float(a), CAMERA_ELEVATION_DEG) for p, a in zip(lookat, azimuth,
                                                                                                 strict=True)]


# ----------------------------------------------------------------------------------------------------- rendering


def render_model(world):
    """The world's MuJoCo model to render: its spec with a 1 m checker floor (so that motion shows when the camera
    follows the object), a gradient sky and its light made directional (even light wherever the robots walk).
    Same bodies and joints, so the world's ``qpos`` rows apply unchanged."""
    import mujoco

    spec = world.spec.copy()
    spec.add_texture(name='render_floor', type=mujoco.mjtTexture.mjTEXTURE_2D,
                     builtin=mujoco.mjtBuiltin.mjBUILTIN_CHECKER, width=512, height=512, rgb1=[0.82, 0.82, 0.82],
                     rgb2=[0.7, 0.7, 0.7], mark=mujoco.mjtMark.mjMARK_EDGE, markrgb=[0.55, 0.55, 0.55])
    spec.add_texture(name='render_sky', type=mujoco.mjtTexture.mjTEXTURE_SKYBOX,
                     builtin=mujoco.mjtBuiltin.mjBUILTIN_GRADIENT, width=512, height=3072, rgb1=[0.6, 0.75, 0.9],
                     rgb2=[0.95, 0.95, 0.97])
    material = spec.add_material(name='render_floor', texrepeat=[1, 1], texuniform=True)
    material.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = 'render_floor'
    for geom in spec.geoms:
        if geom.name == 'floor':
            geom.material, geom.rgba = 'render_floor', [1, 1, 1, 1]
    for light in spec.lights:
        light.type = mujoco.mjtLightType.mjLIGHT_DIRECTIONAL
    return spec.compile()


def render_states(world, qpos: Iterable[np.ndarray], cameras: Iterable, size: tuple[int, int],
                  shadows: bool = True, multisample: bool = True) -> Iterator[np.ndarray]:
    """RGB images (height, width, 3) of ``world`` (:func:`render_model`) in each state of ``qpos`` seen from the
    matching camera; nothing is simulated (kinematics only). A human leader's hands (mocap spheres) are drawn on
    the object's handles. Needs an offscreen GL (``MUJOCO_GL=egl``, the default set here, or ``osmesa``)."""
    os.environ.setdefault('MUJOCO_GL', 'egl')
    import mujoco

    m = render_model(world)
    d = mujoco.MjData(m)
    width, height = size
    m.vis.global_.offwidth = max(m.vis.global_.offwidth, width)
    m.vis.global_.offheight = max(m.vis.global_.offheight, height)
    m.vis.quality.offsamples = 4 if multisample else 0      # read when the renderer's context is made
    human = getattr(world, 'human', None)
    adr = object_qpos_adr(world)
    with mujoco.Renderer(m, height, width) as renderer:
        renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = int(shadows)
        for q, cam in zip(qpos, cameras, strict=True):
            d.qpos[:] = q
            if human is not None:
                obj = d.qpos[adr:adr + 7]
                R = matrix_from_quat_xyzw(np.array([obj[4], obj[5], obj[6], obj[3]]))
                for k, g in enumerate(human.points):
                    d.mocap_pos[human.mocap[k]] = obj[:3] + R @ g
            mujoco.mj_kinematics(m, d)
            mujoco.mj_comPos(m, d)
            mujoco.mj_camlight(m, d)
            renderer.update_scene(d, cam)
            yield renderer.render()


def _overlay_font(size_px: int):
    from matplotlib import font_manager
    from PIL import ImageFont

    return ImageFont.truetype(font_manager.findfont(font_manager.FontProperties(family='DejaVu Sans Mono')), size_px)


def overlay_text(image: np.ndarray, lines: Sequence[str], font) -> np.ndarray:
    """``lines`` written at the top left of ``image`` on a dark band (PIL)."""
    from PIL import Image, ImageDraw

    img = Image.fromarray(image)
    draw = ImageDraw.Draw(img, 'RGBA')
    pad = max(2, font.size // 3)
    line_h = font.size + pad
    width = max(int(draw.textlength(line, font=font)) for line in lines) + 2 * pad
    draw.rectangle([0, 0, width, len(lines) * line_h + pad], fill=(0, 0, 0, 150))
    for k, line in enumerate(lines):
        draw.text((pad, pad + k * line_h), line, font=font, fill=(255, 255, 255, 255))
    return np.asarray(img)


def frame_lines(frames: RunFrames, k: int) -> list[str]:
    vx, vy, wz = frames.command[k]
    return [f'{frames.title}  t = {frames.t_s[k]:6.2f} s',
            f'{frames.command_label}: vx {vx:+.2f} m/s  vy {vy:+.2f} m/s  yaw rate {wz:+.2f} rad/s']


def write_video(frames: RunFrames, world, path: pathlib.Path, size: tuple[int, int] = VIDEO_SIZE,
                log: Callable[[str], None] | None = None, log_every_s: float = 10.0) -> VideoStats:
    """Render ``frames`` of ``world`` (camera following the object, time and command overlaid; no shadows, no
    multisampling) and encode them as H.264 (yuv420p, CRF 23) at the frames' rate into ``path`` (.mp4)."""
    import imageio_ffmpeg

    path = pathlib.Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    width, height = size
    fps = frames.frame_rate_hz
    font = _overlay_font(max(10, height // 26))
    wall0 = last_log = time.monotonic()
    cpu0 = time.process_time()
    writer = imageio_ffmpeg.write_frames(str(path), (width, height), fps=fps, codec='libx264', quality=None,
                                         macro_block_size=2, pix_fmt_out='yuv420p',
                                         output_params=['-crf', '23', '-preset', 'veryfast', '-movflags', '+faststart'])
    writer.send(None)
    n = len(frames.t_s)
    try:
        images = render_states(world, frames.qpos, follow_cameras(world, frames.t_s, frames.qpos), size,
                               shadows=False, multisample=False)
        for k, image in enumerate(images):
            writer.send(np.ascontiguousarray(overlay_text(image, frame_lines(frames, k), font)))
            now = time.monotonic()
            if log is not None and now - last_log >= log_every_s:
                log(f'video: {k + 1}/{n} frames, {(k + 1) / (now - wall0):.1f} frames/s')
                last_log = now
    finally:
        writer.close()
    return VideoStats(path, n, fps, (width, height), time.monotonic() - wall0, time.process_time() - cpu0)


@dataclasses.dataclass(frozen=True)
class VideoInfo:
    """What a decoder reads back from a video file."""

    frames: int
    size: tuple[int, int]
    frame_rate_hz: float
    duration_s: float
    codec: str


def video_info(path: pathlib.Path) -> VideoInfo:
    """Decode ``path`` with imageio-ffmpeg and count its frames (every frame is decoded)."""
    import imageio_ffmpeg

    reader = imageio_ffmpeg.read_frames(str(path))
    meta = next(reader)
    count = sum(1 for _ in reader)
    return VideoInfo(count, tuple(meta['size']), float(meta['fps']), float(meta['duration']), str(meta['codec']))


# ----------------------------------------------------------------------------------------------------- the two ways


def render_run_video(npz, scenario: Scenario, path: pathlib.Path, size: tuple[int, int] = VIDEO_SIZE,
                     log: Callable[[str], None] | None = None) -> VideoStats:
    """``path`` (run.mp4) from a run's ``timeseries.npz``, in the scenario's world."""
    from coop_sim.coop_world import CoopWorld

    frames = frames_from_timeseries(npz, scenario)
    return write_video(frames, CoopWorld(scenario), path, size, log)


def render_recording_video(recording: pathlib.Path, path: pathlib.Path, size: tuple[int, int] = VIDEO_SIZE,
                           scenario: Scenario | None = None, salvage: bool = False,
                           log: Callable[[str], None] | None = None) -> VideoStats:
    """``path`` from an MCAP recording alone (its scenario attachment, unless ``scenario`` is given)."""
    from coop_sim.coop_world import CoopWorld

    scenario = scenario or scenario_of_recording(recording, salvage)
    world = CoopWorld(scenario)
    return write_video(frames_from_recording(recording, world, salvage=salvage), world, path, size, log)


def write_run_video(out: pathlib.Path, scenario: Scenario, size: tuple[int, int], prog: str) -> VideoStats | None:
    """``out/run.mp4`` from ``out/timeseries.npz`` after a run, progress and the result on stderr as ``prog``;
    None (and the reason on stderr) when it cannot be written: a video must not hide the run's metrics."""
    import sys

    def log(text: str) -> None:
        print(f'{prog}: {text}', file=sys.stderr, flush=True)

    try:
        stats = render_run_video(pathlib.Path(out) / 'timeseries.npz', scenario, pathlib.Path(out) / RUN_VIDEO, size,
                                 log)
    except Exception as exc:  # noqa: BLE001 - reported, the run's results stand
        log(f'{RUN_VIDEO} not written: {type(exc).__name__}: {exc}')
        return None
    log(f'video {stats.text()}')
    return stats
