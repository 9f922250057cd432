"""The figures of a run from its MCAP recording alone (no sim output needed).

:func:`series_from_recording` reads ``/leader/gait_state``, ``/follower/gait_state`` (CoM, delta_p),
``/object/pose`` and the ``footstep_plan`` topics, by their header stamps (sim time), and the teleop's
``/leader/cmd_vel`` or ``/human/cmd_vel`` twists, by their log times (sim time when recorded with ``--clock
sim``), into the ``timeseries.npz`` layout; :func:`recording_figures` draws ``velocity.png`` (the paper's
Fig. 5 in the object frame, against the recorded commanded twists when there are any) and ``footsteps.png``
(every planned support footstep of each agent, and the object's path) from them.
"""

from __future__ import annotations

import pathlib

import numpy as np

from coop_control.rotations import yaw_of_quat_wxyz
from coop_control.task import reference_path
from coop_ros import mcap_io
from coop_sim.plots import footsteps_figure, reference_title, velocity_figure

COMMAND_TOPICS = ('/leader/cmd_vel', '/human/cmd_vel')     # what a teleoperated run followed (object frame)


def _stamp_s(msg) -> float:
    return msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec


def series_from_recording(path: pathlib.Path, salvage: bool = False) -> tuple[dict, dict]:
    """(arrays in the ``timeseries.npz`` layout, support footsteps per agent) from an MCAP file: every agent
namespace's gait states and plans (``/leader``, ``/follower``, ``/follower_<k>``).

    Raises :class:`coop_ros.mcap_io.McapReadError` for an unreadable file, ``ValueError`` for one without
    gait states.
    """
    com: dict[str, list] = {}
    delta_p: dict[str, list] = {}
    obj: list = []
    supports: dict[str, dict] = {}
    commands: dict[str, list] = {c: [] for c in COMMAND_TOPICS}
    for topic, log_time_ns, msg in mcap_io.read_messages(path, salvage=salvage):
        agent = topic.split('/')[1] if topic.count('/') >= 2 else ''
        is_agent = agent == 'leader' or agent == 'follower' or agent.startswith('follower_')
        if topic.endswith('/gait_state') and is_agent:
            t = _stamp_s(msg)
            com.setdefault(agent, []).append((t, msg.com.x, msg.com.y, msg.com.z))
            if agent != 'leader':
                delta_p.setdefault(agent, []).append((t, msg.delta_p.x, msg.delta_p.y))
        elif topic.endswith('/footstep_plan') and is_agent:
            for s in msg.steps:
                supports.setdefault(agent, {})[round(s.t_start, 3)] = (s.x, s.y, s.theta, s.foot)
        elif topic in commands:
            commands[topic].append((1e-9 * log_time_ns, msg.linear.x, msg.linear.y, msg.angular.z))
        elif topic == '/object/pose':
            q = msg.pose.orientation
            yaw = yaw_of_quat_wxyz(q.w, q.x, q.y, q.z)
            obj.append((_stamp_s(msg), msg.pose.position.x, msg.pose.position.y, msg.pose.position.z, yaw))
    base = next((com[a] for a in sorted(com) if a != 'leader'), com.get('leader'))
    if not base:
        raise ValueError(f'{path}: no /leader/gait_state or /follower/gait_state messages to plot')
    t = np.array([r[0] for r in base])
    out = {'t': t, **{f'delta_p_{a}': np.array(rows).reshape(-1, 3) for a, rows in delta_p.items()}}
    if not delta_p:
        out['delta_p_follower'] = np.zeros((0, 3))
    for agent, rows in com.items():
        if rows:
            a = np.array(sorted(rows))
            out[f'com_{agent}'] = np.stack([np.interp(t, a[:, 0], a[:, k]) for k in (1, 2, 3)], axis=1)
    if obj:
        a = np.array(sorted(obj))
        out['object'] = np.stack([np.interp(t, a[:, 0], a[:, k]) for k in (1, 2, 3, 4)], axis=1)
    source = next((c for c in COMMAND_TOPICS if commands[c]), None)
    if source is not None:
        rows = _profile(sorted(commands[source]))
        at = np.searchsorted([r[0] for r in rows], t, side='right') - 1
        out['commanded_velocity'] = np.array([rows[k][1:] if k >= 0 else (0.0, 0.0, 0.0) for k in at])
        out['reference'] = reference_path(rows, t)
        out['reference_source'] = np.array(source)
    steps = {a: np.array([v for _, v in sorted(s.items())]).reshape(-1, 4) for a, s in supports.items()}
    return out, steps


def _profile(twists: list[tuple[float, float, float, float]]) -> list[tuple[float, float, float, float]]:
    """Rows (t, vx, vy, yaw rate) where the recorded twist changes (a velocity profile, times increasing)."""
    rows: list[tuple[float, float, float, float]] = []
    for row in twists:
        if not rows or (row[0] > rows[-1][0] and row[1:] != rows[-1][1:]):
            rows.append(row)
        elif row[0] <= rows[-1][0]:
            rows[-1] = (rows[-1][0], *row[1:])       # the same instant: the later message counts
    return rows


def recording_figures(series: dict, steps: dict, out: pathlib.Path, name: str) -> None:
    """``out/velocity.png`` and ``out/footsteps.png`` of a recording's :func:`series_from_recording`."""
    out = pathlib.Path(out)
    out.mkdir(parents=True, exist_ok=True)
    title = reference_title(series, name)
    velocity_figure(series, out / 'velocity.png', title=title)
    footsteps_figure(series, out / 'footsteps.png', steps=steps, title=f'{title}: planned supports')
