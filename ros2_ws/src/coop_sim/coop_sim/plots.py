"""Figures of a run, from the sim's ``timeseries.npz`` (matplotlib, Agg; no display needed)."""

from __future__ import annotations

import pathlib

import matplotlib

matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def _window_velocity(t: np.ndarray, x: np.ndarray, window_s: float = 0.6) -> tuple[np.ndarray, np.ndarray]:
    """Velocity averaged over a sliding window (one step period), to see through the gait sway."""
    n = max(1, int(round(window_s / max(np.median(np.diff(t)), 1e-9))))
    if len(t) <= n:
        return t, np.zeros_like(t)
    return t[n:] - 0.5 * window_s, (x[n:] - x[:-n]) / (t[n:] - t[:-n])


def velocity_figure(npz_path: pathlib.Path | dict, png_path: pathlib.Path, title: str = '') -> None:
    """The paper's Fig. 5: x-velocity of leader and follower CoM vs the commanded object velocity; delta_p x.

    ``npz_path``: the sim's ``timeseries.npz``, or a mapping with the same arrays (see
    :func:`coop_sim.recording_plots.series_from_recording`);
    without ``commanded_velocity`` the object's measured velocity is drawn instead.
    """
    d = np.load(npz_path) if isinstance(npz_path, str | pathlib.Path) else npz_path
    t = d['t']
    fig, (ax_v, ax_d) = plt.subplots(1, 2, figsize=(11, 4))
    if 'commanded_velocity' in d and len(d['commanded_velocity']):
        ax_v.plot(t, d['commanded_velocity'][:, 0], 'k--', label='object reference')
    elif 'object' in d and len(d['object']):
        tv, v = _window_velocity(t, d['object'][:, 0])
        ax_v.plot(tv, v, 'k--', label='object (measured)')
    for agent, colour in (('leader', 'tab:red'), ('follower', 'tab:blue')):
        key = f'com_{agent}'
        if key in d and len(d[key]):
            tv, v = _window_velocity(t, d[key][:, 0])
            ax_v.plot(tv, v, color=colour, label=f'{agent} CoM')
    ax_v.set_xlabel('time [s]')
    ax_v.set_ylabel('x velocity [m/s]')
    ax_v.set_title('CoM x-velocity (0.6 s window)')
    ax_v.legend()
    ax_v.grid(alpha=0.3)
    dp = d['delta_p_follower'] if 'delta_p_follower' in d else np.zeros((0, 3))
    if len(dp):
        ax_d.plot(dp[:, 0], dp[:, 1], color='tab:blue')
    ax_d.set_xlabel('time [s]')
    ax_d.set_ylabel('delta_p x [m]')
    ax_d.set_title('follower nominal displacement')
    ax_d.grid(alpha=0.3)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(png_path, dpi=110)
    plt.close(fig)


AGENT_COLOURS = {'leader': 'tab:red', 'follower': 'tab:blue'}


def footsteps_figure(series, png_path: pathlib.Path, steps: dict | None = None, obstacles=(), title: str = '',
                     foot_size_m: tuple[float, float] = (0.18, 0.07), safety_margin_m: float | None = None) -> None:
    """Top view (the paper's Fig. 9): footsteps of both robots as foot rectangles, obstacles with their
    safety circles, the object's path (and its reference when there is one).

    ``series``: ``timeseries.npz`` (path or mapping) or the arrays
    :func:`coop_sim.recording_plots.series_from_recording` rebuilds from an MCAP.
    ``steps``: {agent: rows (x, y, yaw, foot, ...)}; None: the landed footsteps ``landed_<agent>`` of the npz.
    Left feet are drawn filled, right feet hollow. ``obstacles``: :class:`coop_sim.scenario.ObstacleSpec`;
    an obstacle known to a footstep planner gets a dashed circle, its planner radius (footprint circle +
    ``safety_margin_m``, the follower planner's margin by default).
    """
    from matplotlib.patches import Circle, Rectangle

    d = np.load(series) if isinstance(series, str | pathlib.Path) else series
    if steps is None:
        steps = {a: d[f'landed_{a}'] for a in AGENT_COLOURS if f'landed_{a}' in d}
    if safety_margin_m is None:
        from coop_control.follower_planner import FollowerPlannerParams

        safety_margin_m = FollowerPlannerParams().limits.obstacle_margin_m
    length, width = foot_size_m
    fig, ax = plt.subplots(figsize=(9, 6))
    xs, ys = [], []
    for agent, colour in AGENT_COLOURS.items():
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
        if o.known_to:
            ax.add_patch(Circle((o.x, o.y), o.footprint_radius_m + safety_margin_m, fill=False, ls='--',
                                color='k', lw=0.8, label='planner safety circle' if k == 0 else None))
        r = o.footprint_radius_m + safety_margin_m
        xs += [o.x - r, o.x + r]
        ys += [o.y - r, o.y + r]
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
    ax.set_title(title or 'footsteps')
    fig.tight_layout()
    fig.savefig(png_path, dpi=110)
    plt.close(fig)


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
    agents = [a for a in AGENT_COLOURS if f'true_w_{a}' in d and len(d[f'true_w_{a}'])]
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
                ax.plot(cmd[:, 0], cmd[:, 5 + k], color=AGENT_COLOURS[agent], label='w_hat')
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
    jobs = {'velocity.png': lambda: velocity_figure(npz, out / 'velocity.png', title=scenario.name),
            'footsteps.png': lambda: footsteps_figure(npz, out / 'footsteps.png', obstacles=scenario.obstacles,
                                                      title=f'{scenario.name}: landed footsteps'),
            'observer.png': lambda: observer_figure(npz, out / 'observer.png',
                                                    title=f'{scenario.name}: w_hat against the true w')}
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
