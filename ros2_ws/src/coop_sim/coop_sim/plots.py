"""Figures of a run, from the sim's ``timeseries.npz`` (matplotlib, Agg; no display needed)."""

from __future__ import annotations

import pathlib

import matplotlib

matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

AGENT_COLOURS = {'leader': 'tab:red', 'follower': 'tab:blue'}
FOLLOWER_COLOURS = ('tab:blue', 'tab:green', 'tab:purple', 'tab:orange', 'tab:brown', 'tab:cyan')   # follower_k


def agent_colour(agent: str) -> str:
    """The colour of an agent in every figure: the leader red, the followers blue, green, purple, ... in order."""
    if agent in AGENT_COLOURS:
        return AGENT_COLOURS[agent]
    k = agent.rpartition('_')[2]
    return FOLLOWER_COLOURS[(int(k) - 1) % len(FOLLOWER_COLOURS)] if k.isdigit() else 'k'


def _series(source) -> dict:
    return np.load(source) if isinstance(source, str | pathlib.Path) else source


def run_agents(series) -> list[str]:
    """The agents of a time series (its ``com_<agent>`` or ``base_<agent>`` arrays), leader first."""
    names = {k.split('_', 1)[1] for k in series if k.startswith(('com_', 'base_')) and len(series[k])}
    return sorted(names, key=lambda a: (a != 'leader', a))


def reference_title(series, name: str) -> str:
    """``name``, and for a teleoperated run what it followed (the ``reference_source`` of the time series)."""
    source = str(series['reference_source']) if 'reference_source' in series else 'scenario'
    return name if source == 'scenario' else f'{name}, teleoperated: judged by the twists on {source}'


def velocity_figure(npz_path: pathlib.Path | dict, png_path: pathlib.Path, title: str = '') -> None:
    """:func:`velocity_plot` of ``npz_path`` written to ``png_path``."""
    fig = velocity_plot(npz_path, title)
    fig.savefig(png_path, dpi=100)
    plt.close(fig)


def velocity_plot(npz_path: pathlib.Path | dict, title: str = ''):
    """The paper's Fig. 5 in the object frame: one row per follower, its CoM's forward and lateral velocity and
    the object's (gait-cycle windows, :mod:`coop_sim.object_frame`) against the commanded twist in the same frame
    (the object's, and carried rigidly to the follower's start point: v + w x r), the yaw rate, and delta_p.

    ``npz_path``: the sim's ``timeseries.npz``, or a mapping with the same arrays (see
    :func:`coop_sim.recording_plots.series_from_recording`); without ``commanded_velocity`` only the measured
    velocities are drawn. Returns the matplotlib figure (rows of four axes).
    """
    from coop_sim.object_frame import (
        carried_point_velocity,
        object_frame_velocity,
        point_in_object_frame,
        yaw_rate,
    )

    d = _series(npz_path)
    t = np.asarray(d['t'])
    obj = np.asarray(d['object']) if 'object' in d and len(d['object']) else None
    commanded = np.asarray(d['commanded_velocity']) if 'commanded_velocity' in d and len(d['commanded_velocity']) \
        else None
    followers = [a for a in run_agents(d) if a != 'leader'] or run_agents(d)[:1]
    rows = max(1, len(followers))
    fig, axes = plt.subplots(rows, 4, figsize=(17, 3.6 * rows), squeeze=False)
    yaw = obj[:, 3] if obj is not None else np.zeros(len(t))
    if obj is not None:
        t_obj, v_obj = object_frame_velocity(t, obj[:, :2], yaw)
        t_yaw, w_obj = yaw_rate(t, yaw)
    for row, agent in zip(axes, followers or [None], strict=True):
        ax_f, ax_l, ax_w, ax_d = row
        key = f'com_{agent}' if f'com_{agent}' in d else f'base_{agent}'
        points = np.asarray(d[key]) if agent is not None and key in d else None
        for k, ax in ((0, ax_f), (1, ax_l)):
            if commanded is not None:
                ax.plot(t, commanded[:, k], 'k--', lw=1.0, label='commanded (object)')
            if obj is not None:
                ax.plot(t_obj, v_obj[:, k], color='0.45', lw=1.0, label='object')
            if points is not None and len(points):
                if commanded is not None and obj is not None:
                    r = point_in_object_frame(points[0], obj[0, :2], yaw[0])
                    ax.plot(t, carried_point_velocity(commanded, r)[:, k], ':', color=agent_colour(agent),
                            lw=1.2, label=f'commanded at the {agent}')
                if obj is not None:
                    tv, v = object_frame_velocity(t, points[:, :2], yaw)
                    ax.plot(tv, v[:, k], color=agent_colour(agent), label=f'{agent} CoM')
            ax.set_xlabel('time [s]')
            ax.set_ylabel(('forward' if k == 0 else 'lateral') + ' velocity, object frame [m/s]')
            ax.grid(alpha=0.3)
            ax.legend(fontsize=7)
        ax_f.set_title(f'{agent}: forward (gait-cycle window)')
        ax_l.set_title(f'{agent}: lateral (gait-cycle window)')
        if commanded is not None:
            ax_w.plot(t, commanded[:, 2], 'k--', lw=1.0, label='commanded')
        if obj is not None:
            ax_w.plot(t_yaw, w_obj, color='0.45', label='object')
        ax_w.set_xlabel('time [s]')
        ax_w.set_ylabel('yaw rate [rad/s]')
        ax_w.set_title('object yaw rate')
        ax_w.grid(alpha=0.3)
        ax_w.legend(fontsize=7)
        dp = np.asarray(d[f'delta_p_{agent}']) if f'delta_p_{agent}' in d else np.zeros((0, 3))
        if len(dp):
            ax_d.plot(dp[:, 0], dp[:, 1], color=agent_colour(agent), label='x')
            ax_d.plot(dp[:, 0], dp[:, 2], '--', color=agent_colour(agent), label='y')
            ax_d.legend(fontsize=7)
        ax_d.set_xlabel('time [s]')
        ax_d.set_ylabel('delta_p [m] (frame F)')
        ax_d.set_title(f'{agent}: nominal displacement')
        ax_d.grid(alpha=0.3)
    fig.suptitle(title)
    fig.tight_layout()
    return fig


def default_planner_margins_m() -> dict[str, float]:
    """Each planner's default ``StepLimits.obstacle_margin_m`` (:mod:`coop_control.step_limits`)."""
    from coop_control.follower_planner import FollowerPlannerParams
    from coop_control.leader_planner import LeaderPlannerParams

    return {'leader': LeaderPlannerParams().limits.obstacle_margin_m,
            'follower': FollowerPlannerParams().limits.obstacle_margin_m}


def scenario_planner_circles(obstacles, margins_m: dict[str, float] | None = None,
                             followers: tuple[str, ...] = ('follower',)) -> dict[str, np.ndarray]:
    """{agent: (n, 3) circles its footstep planner keeps out of}: the obstacles known to it (``known_to``) with
    its margin (:func:`coop_control.obstacles.planner_circles`; default margins :func:`default_planner_margins_m`,
    the ``follower`` one for each of ``followers``)."""
    from coop_control.obstacles import planner_circles

    margins_m = dict(margins_m or default_planner_margins_m())
    if 'follower' in margins_m:
        margins_m.update({f: margins_m['follower'] for f in followers if f not in margins_m})
        if 'follower' not in followers:
            del margins_m['follower']

    def known(o, a: str) -> bool:
        return o.known_to_agent(a) if hasattr(o, 'known_to_agent') else a in getattr(o, 'known_to', ())

    return {a: planner_circles([o for o in obstacles if known(o, a)], m) for a, m in margins_m.items()}


def run_planner_circles(out: pathlib.Path, scenario) -> dict[str, np.ndarray]:
    """The planners' circles of a run directory: from each agent's own parameter file there (its own map and, for
    the follower, its own margin), else from the scenario with the default margins."""
    from coop_control.follower_config import load_follower_config
    from coop_control.obstacles import planner_circles
    from coop_control.task import LeaderParams
    from coop_sim.agent_files import LEADER_PARAMS_FILE, params_file

    out = pathlib.Path(out)
    circles = scenario_planner_circles(scenario.obstacles, followers=scenario.follower_names)
    margins = default_planner_margins_m()
    for name in scenario.follower_names:
        if (out / params_file(name)).exists():
            config = load_follower_config(out / params_file(name))
            circles[name] = planner_circles(config.obstacles, config.planner.limits.obstacle_margin_m)
    if (out / LEADER_PARAMS_FILE).exists():
        circles['leader'] = planner_circles(LeaderParams.from_yaml(out / LEADER_PARAMS_FILE).obstacles,
                                            margins['leader'])
    return circles


def draw_footsteps(ax, series, steps: dict | None = None, obstacles=(), foot_size_m: tuple[float, float] = (0.18, 0.07),
                   circles: dict[str, np.ndarray] | None = None) -> None:
    """The top view of :func:`footsteps_figure` into the axes ``ax``. Each planner circle is a dashed
    ``Circle`` patch in its agent's colour with ``gid`` ``planner_circle/<agent>``."""
    from matplotlib.patches import Circle, Rectangle

    d = _series(series)
    if steps is None:
        steps = {a: d[f'landed_{a}'] for a in run_agents(d) if f'landed_{a}' in d}
    if circles is None:
        followers = tuple(a for a in steps if a != 'leader') or ('follower',)
        circles = scenario_planner_circles(obstacles, followers=followers)
    length, width = foot_size_m
    xs, ys = [], []
    for agent in steps:
        colour = agent_colour(agent)
        rows = np.asarray(steps.get(agent, np.zeros((0, 4))), dtype=float)
        rows = rows.reshape(len(rows), -1) if rows.size else np.zeros((0, 4))
        for k, row in enumerate(rows):
            x, y, theta, foot = row[:4]
            c, s = np.cos(theta), np.sin(theta)
            corner = (x - 0.5 * length * c + 0.5 * width * s, y - 0.5 * length * s - 0.5 * width * c)
            left = int(foot) == 0
            ax.add_patch(Rectangle(corner, length, width, angle=float(np.degrees(theta)), fill=left, alpha=0.9,
                                   facecolor=colour if left else 'none', edgecolor=colour, lw=0.7,
                                   label=f'{agent} footsteps (left filled)' if k == 0 else None))
            xs.append(x)
            ys.append(y)
    for k, o in enumerate(obstacles):
        if o.kind == 'cylinder':
            ax.add_patch(Circle((o.x, o.y), o.radius_m, color='0.35', alpha=0.6,
                                label='obstacle' if k == 0 else None))
        else:
            sx, sy = o.size_m[0], o.size_m[1]
            c, s = np.cos(o.yaw_rad), np.sin(o.yaw_rad)
            corner = (o.x - 0.5 * sx * c + 0.5 * sy * s, o.y - 0.5 * sx * s - 0.5 * sy * c)
            ax.add_patch(Rectangle(corner, sx, sy, angle=float(np.degrees(o.yaw_rad)), color='0.35', alpha=0.6,
                                   label='obstacle' if k == 0 else None))
        xs += [o.x - o.footprint_radius_m, o.x + o.footprint_radius_m]
        ys += [o.y - o.footprint_radius_m, o.y + o.footprint_radius_m]
    for i, (agent, rows) in enumerate(circles.items()):
        dashes = (4.0 * i, (4.0, 4.0 * (len(circles) - 1) or 4.0))    # one agent's dashes between the other's
        for k, (cx, cy, r) in enumerate(np.asarray(rows).reshape(-1, 3)):
            ax.add_patch(Circle((cx, cy), r, fill=False, ls=dashes, lw=0.9, color=agent_colour(agent),
                                gid=f'planner_circle/{agent}',
                                label=f'{agent} planner: footprint + margin' if k == 0 else None))
            xs += [cx - r, cx + r]
            ys += [cy - r, cy + r]
    if 'reference' in d and len(d['reference']):
        ax.plot(d['reference'][:, 0], d['reference'][:, 1], '--', color='0.5', lw=1.0, label='object reference')
    if 'object' in d and len(d['object']):
        ax.plot(d['object'][:, 0], d['object'][:, 1], 'k-', lw=1.5, label='object path')
        xs += list(d['object'][:, 0])
        ys += list(d['object'][:, 1])
    if xs:
        pad = 0.3
        ax.set_xlim(min(xs) - pad, max(xs) + pad)
        ax.set_ylim(min(ys) - pad, max(ys) + pad)
    ax.set_aspect('equal')
    ax.set_xlabel('x [m]')
    ax.set_ylabel('y [m]')
    ax.legend(loc='best', fontsize=7)
    ax.grid(alpha=0.3)


def footsteps_figure(series, png_path: pathlib.Path, steps: dict | None = None, obstacles=(), title: str = '',
                     foot_size_m: tuple[float, float] = (0.18, 0.07),
                     circles: dict[str, np.ndarray] | None = None) -> None:
    """:func:`footsteps_plot` written to ``png_path``."""
    fig = footsteps_plot(series, steps, obstacles, title, foot_size_m, circles)
    fig.savefig(png_path, dpi=110)
    plt.close(fig)


def footsteps_plot(series, steps: dict | None = None, obstacles=(), title: str = '',
                   foot_size_m: tuple[float, float] = (0.18, 0.07), circles: dict[str, np.ndarray] | None = None):
    """Top view (the paper's Fig. 9): footsteps of the robots as foot rectangles, the obstacles, the circles
    each footstep planner keeps its steps out of (footprint circle + its ``StepLimits.obstacle_margin_m``), the
    object's path and its reference when there is one. With more than one follower, one panel per follower
    (its footsteps beside the leader's, its own planner's circles). Returns the matplotlib figure.

    ``series``: ``timeseries.npz`` (path or mapping) or the arrays
    :func:`coop_sim.recording_plots.series_from_recording` rebuilds from an MCAP.
    ``steps``: {agent: rows (x, y, yaw, foot, ...)}; None: the landed footsteps ``landed_<agent>`` of the npz.
    Left feet are drawn filled, right feet hollow. ``obstacles``: :class:`coop_sim.scenario.ScenarioObstacle`;
    ``circles``: {agent: (n, 3) planner circles} (:func:`run_planner_circles`); None: the obstacles known to
    each planner with its default margin (:func:`scenario_planner_circles`).
    """
    d = _series(series)
    if steps is None:
        steps = {a: d[f'landed_{a}'] for a in run_agents(d) if f'landed_{a}' in d}
    followers = [a for a in steps if a != 'leader']
    if len(followers) <= 1:
        fig, ax = plt.subplots(figsize=(9, 6))
        draw_footsteps(ax, series, steps, obstacles, foot_size_m, circles)
        ax.set_title(title or 'footsteps')
        fig.tight_layout()
        return fig
    fig, axes = plt.subplots(len(followers), 1, figsize=(9, 4.5 * len(followers)), squeeze=False)
    for ax, f in zip(axes[:, 0], followers, strict=True):
        own = {a: rows for a, rows in steps.items() if a in ('leader', f)}
        own_circles = (scenario_planner_circles(obstacles, followers=(f,)) if circles is None
                       else {a: c for a, c in circles.items() if a in ('leader', f)})
        draw_footsteps(ax, series, own, obstacles, foot_size_m, own_circles)
        ax.set_title(f'{f}: footsteps')
    fig.suptitle(title or 'footsteps')
    fig.tight_layout(rect=(0.0, 0.0, 1.0, 0.98))
    return fig


def render_snapshots(npz_path, scenario, frames: int = 8, size: tuple[int, int] = (640, 480),
                     follow: bool = False) -> list[np.ndarray]:
    """Offscreen MuJoCo renders (RGB arrays) of the run's saved states ``snapshot_qpos`` (every 0.5 s of the
    run, see ``coop_sim.episode``), ``frames`` of them evenly spread; the world is rebuilt from the scenario
    (same model), nothing is simulated. One fixed camera that sees the whole object path, or with ``follow`` the
    camera that follows the object (:func:`coop_sim.video.follow_cameras`, as in the run's video). Needs an
    offscreen GL (``MUJOCO_GL=egl`` or ``osmesa``)."""
    from coop_sim.coop_world import CoopWorld
    from coop_sim.video import follow_cameras, free_camera, render_states

    d = np.load(npz_path) if isinstance(npz_path, str | pathlib.Path) else npz_path
    qpos = np.asarray(d['snapshot_qpos'])
    if not len(qpos):
        raise ValueError('no snapshot_qpos in the time series')
    world = CoopWorld(scenario)
    if qpos.shape[1] != world.model.nq:
        raise ValueError(f'snapshot_qpos has {qpos.shape[1]} coordinates, the world {world.model.nq}')
    index = np.unique(np.linspace(0, len(qpos) - 1, min(frames, len(qpos))).round().astype(int))
    if follow:
        cameras = [follow_cameras(world, np.asarray(d['snapshot_t']), qpos)[i] for i in index]
    else:
        obj = np.asarray(d['object'])[:, :3] if 'object' in d and len(d['object']) else np.zeros((1, 3))
        lo, hi = obj.min(axis=0), obj.max(axis=0)
        camera = free_camera([0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1]), 0.5],
                             3.2 + 1.2 * float(np.hypot(*(hi[:2] - lo[:2]))), -60.0, -35.0)
        cameras = [camera] * len(index)
    return [img.copy() for img in render_states(world, qpos[index], cameras, size)]


def snapshots_figure(npz_path, scenario, png_path: pathlib.Path, frames: int = 8, title: str = '') -> None:
    """Stroboscopic view (the paper's Figs. 6-8): the saved states rendered from one fixed camera and overlaid
    (what differs from the per-pixel median of the frames, i.e. the moving robots and object, is painted
    in time order, earlier frames fainter), with the individual frames below in a strip, seen from the camera
    that follows the object."""
    d = np.load(npz_path) if isinstance(npz_path, str | pathlib.Path) else npz_path
    images = render_snapshots(d, scenario, frames)
    stack = np.stack(images).astype(float)
    background = np.median(stack, axis=0)
    overlay = background.copy()
    n = len(images)
    for k, img in enumerate(stack):
        moving = np.abs(img - background).sum(axis=2) > 40.0
        alpha = 0.35 + 0.65 * (k + 1) / n
        overlay[moving] = (1 - alpha) * overlay[moving] + alpha * img[moving]
    strip = render_snapshots(d, scenario, frames, follow=True)
    t = np.asarray(d['snapshot_t'])
    index = np.unique(np.linspace(0, len(t) - 1, min(frames, len(t))).round().astype(int))
    cols = min(n, 4)
    rows_strip = int(np.ceil(n / cols))
    fig = plt.figure(figsize=(3 * cols, 6 + 2.3 * rows_strip))
    grid = fig.add_gridspec(1 + rows_strip, cols, height_ratios=[2.6] + [1.0] * rows_strip)
    ax = fig.add_subplot(grid[0, :])
    ax.imshow(overlay.astype(np.uint8))
    ax.set_axis_off()
    ax.set_title(title or 'stroboscopic view')
    for k, img in enumerate(strip):
        a = fig.add_subplot(grid[1 + k // cols, k % cols])
        a.imshow(img)
        a.set_axis_off()
        a.set_title(f't = {t[index[k]]:.1f} s', fontsize=8)
    fig.tight_layout()
    fig.savefig(png_path, dpi=100)
    plt.close(fig)


def observer_figure(npz_path: pathlib.Path | dict, png_path: pathlib.Path, title: str = '') -> None:
    """``observer.png``: per agent (rows) and axis (columns), the w_hat each agent planned against (its gait state's
    disturbance estimate) against the true w of eq. (1) computed by the sim (arrays ``commanded_<agent>`` and
    ``true_w_<agent>``)."""
    d = np.load(npz_path) if isinstance(npz_path, str | pathlib.Path) else npz_path
    agents = [a for a in run_agents(d) if f'true_w_{a}' in d and len(d[f'true_w_{a}'])]
    if not agents:
        raise ValueError('no true_w_<agent> series in the run')
    fig, axes = plt.subplots(len(agents), 2, figsize=(11, 3.2 * len(agents)), squeeze=False)
    t = d['t']
    for row, agent in zip(axes, agents, strict=True):
        true_w = d[f'true_w_{agent}']
        cmd = d[f'commanded_{agent}'] if f'commanded_{agent}' in d else np.zeros((0, 7))
        for k, (ax, axis) in enumerate(zip(row, 'xy', strict=True)):
            ax.plot(t[:len(true_w)], true_w[:, k], color='0.6', lw=0.7, label='true w (eq. 1)')
            if len(cmd):
                ax.plot(cmd[:, 0], cmd[:, 5 + k], color=agent_colour(agent), label='w_hat')
            ax.set_title(f'{agent}: w_{axis}', fontsize=9)
            ax.set_xlabel('time [s]')
            ax.set_ylabel('[m/s^2]')
            ax.grid(alpha=0.3)
            ax.legend(fontsize=8)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(png_path, dpi=110)
    plt.close(fig)


def run_figures(out: pathlib.Path, scenario, snapshots: bool = True) -> dict[str, str]:
    """Every figure of a run directory (its ``timeseries.npz``): velocity.png, footsteps.png, observer.png,
    snapshots.png.
    Returns {figure: 'ok' or the error}; a figure that fails does not stop the others."""
    out = pathlib.Path(out)
    npz = out / 'timeseries.npz'
    title = reference_title(np.load(npz), scenario.name) if npz.exists() else scenario.name
    jobs = {'velocity.png': lambda: velocity_figure(npz, out / 'velocity.png', title=title),
            'footsteps.png': lambda: footsteps_figure(npz, out / 'footsteps.png', obstacles=scenario.obstacles,
                                                      title=f'{title}: landed footsteps',
                                                      circles=run_planner_circles(out, scenario)),
            'observer.png': lambda: observer_figure(npz, out / 'observer.png',
                                                    title=f'{title}: w_hat against the true w')}
    if snapshots:
        jobs['snapshots.png'] = lambda: snapshots_figure(npz, scenario, out / 'snapshots.png', title=scenario.name)
    status = {}
    for name, job in jobs.items():
        try:
            job()
            status[name] = 'ok'
        except Exception as exc:  # a figure must not hide the metrics
            status[name] = f'{type(exc).__name__}: {exc}'
    return status
