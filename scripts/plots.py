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

    ``npz_path``: the sim's ``timeseries.npz``, or a mapping with the same arrays (see ``plot_run.py``);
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
