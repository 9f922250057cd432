"""The figure code (coop_sim.plots) on a short real in-process run: footsteps, velocity, snapshots."""

from __future__ import annotations

import sys

import numpy as np
import pytest
from conftest import REPO_ROOT, short_inprocess_run


@pytest.fixture(scope='module')
def short_run(tmp_path_factory):
    """2 s of s4 in one process (bar, obstacles, lift profile), the follower with its own params file."""
    out = tmp_path_factory.mktemp('short_s4')
    scenario, metrics = short_inprocess_run(out, 's4', 2.0)
    return scenario, out, metrics


def test_short_run_saves_snapshots_and_the_bar_obstacle_distance(short_run):
    scenario, out, metrics = short_run
    d = np.load(out / 'timeseries.npz')
    assert len(d['snapshot_t']) == 5                           # 0, 0.5, ..., 2.0 s
    assert d['snapshot_qpos'].shape[0] == 5 and d['snapshot_qpos'].shape[1] > 70
    assert np.all(np.diff(d['snapshot_t']) > 0.49)
    assert len(d['object_obstacle_distance']) == len(d['t'])
    # the unlifted bar's underside (0.775 m) over the 0.65 m wall: about 0.125 m
    assert 0.08 < metrics['object_obstacle_clearance_m'] < 0.16


def _png_ok(path, min_bytes):
    import matplotlib.image as mpimg

    assert path.stat().st_size > min_bytes
    img = mpimg.imread(path)
    assert img.ndim == 3 and img.shape[0] > 200 and img.shape[1] > 200
    assert float(np.std(img[..., :3])) > 0.02, 'a blank image'


def test_run_figures_writes_non_trivial_pngs(short_run):
    from coop_sim.plots import run_figures

    scenario, out, _ = short_run
    status = run_figures(out, scenario)
    assert status == {'velocity.png': 'ok', 'footsteps.png': 'ok', 'observer.png': 'ok', 'snapshots.png': 'ok'}, status
    _png_ok(out / 'velocity.png', 10_000)
    _png_ok(out / 'observer.png', 10_000)
    _png_ok(out / 'footsteps.png', 10_000)
    _png_ok(out / 'snapshots.png', 50_000)


def test_footsteps_figure_takes_explicit_steps_as_from_a_recording(short_run, tmp_path):
    from coop_sim.plots import footsteps_figure

    scenario, out, _ = short_run
    d = dict(np.load(out / 'timeseries.npz'))
    steps = {a: d[f'landed_{a}'][:, :4] for a in ('leader', 'follower')}
    series = {'t': d['t'], 'object': d['object']}          # what series_from_recording rebuilds from an MCAP
    footsteps_figure(series, tmp_path / 'f.png', steps=steps, obstacles=scenario.obstacles)
    _png_ok(tmp_path / 'f.png', 10_000)


def test_run_all_report_has_one_row_per_scenario_and_links_the_figures(short_run, tmp_path):
    import json

    from coop_sim.plots import run_figures
    from coop_sim.scenario_report import report_md, row_of

    scenario, out, _ = short_run
    run_figures(out, scenario, snapshots=False)
    metrics = json.loads((out / 'metrics.json').read_text())
    row = row_of(out.name, metrics, 12.0, out.parent)
    missing = row_of('s9', None, 1.0, tmp_path, note='wall-clock limit 10 s')
    text = report_md([row, missing], 'in process')
    table = [line for line in text.splitlines() if line.startswith(f'| {out.name} |') or line.startswith('| s9 |')]
    assert len(table) == 2
    assert f'[velocity]({out.name}/velocity.png)' in table[0]
    assert f'{metrics["object_path_rmse_m"]:.3f}' in table[0]
    assert '| no | wall-clock limit 10 s |' in table[1]


def test_run_all_scenarios_help():
    import subprocess

    result = subprocess.run([sys.executable, str(REPO_ROOT / 'scripts' / 'run_all_scenarios.py'), '--help'],
                            capture_output=True, text=True, timeout=60)
    assert result.returncode == 0 and '--out' in result.stdout and 'report.md' in result.stdout


def _planner_circles_drawn(ax) -> dict[str, list[tuple[float, float, float]]]:
    from matplotlib.patches import Circle

    drawn: dict[str, list] = {}
    for p in ax.patches:
        if isinstance(p, Circle) and (p.get_gid() or '').startswith('planner_circle/'):
            drawn.setdefault(p.get_gid().split('/', 1)[1], []).append((*p.center, p.radius))
    return drawn


def test_footsteps_figure_draws_each_planners_obstacle_margin():
    """Every obstacle a planner knows gets that planner's circle: footprint radius + StepLimits.obstacle_margin_m."""
    import matplotlib.pyplot as plt

    from coop_control.step_limits import StepLimits
    from coop_sim.plots import draw_footsteps, scenario_planner_circles
    from coop_sim.scenario import load_scenario

    s2 = load_scenario('s2')
    t = np.linspace(0.0, 5.0, 501)
    series = {'t': t, 'object': np.stack([0.1 * t, 0 * t, 0 * t, 0 * t], axis=1)}
    margin = StepLimits().obstacle_margin_m
    fig, ax = plt.subplots()
    draw_footsteps(ax, series, steps={}, obstacles=s2.obstacles)
    drawn = _planner_circles_drawn(ax)
    for agent in ('leader', 'follower'):
        expected = sorted((o.x, o.y, o.footprint_radius_m + margin) for o in s2.obstacles_for(agent))
        assert len(expected) == 3
        assert np.array(sorted(drawn[agent])) == pytest.approx(np.array(expected))
    # the box (0.4 x 0.6 m): its footprint circle 0.36 m, the planners' 0.48 m
    assert (2.5, -0.1, pytest.approx(0.5 * np.hypot(0.4, 0.6) + margin)) in drawn['follower']
    path = [line for line in ax.lines if line.get_label() == 'object path']
    assert len(path) == 1 and path[0].get_xdata()[-1] == pytest.approx(0.5)
    plt.close(fig)
    fig, ax = plt.subplots()
    draw_footsteps(ax, series, steps={}, obstacles=s2.obstacles,
                   circles=scenario_planner_circles(s2.obstacles, {'follower': 0.3}))
    assert set(_planner_circles_drawn(ax)) == {'follower'}
    assert sorted(r for _, _, r in _planner_circles_drawn(ax)['follower']) == pytest.approx(
        sorted(o.footprint_radius_m + 0.3 for o in s2.obstacles))
    plt.close(fig)


def test_run_planner_circles_come_from_the_agents_own_files(short_run):
    """s4: only the follower knows the floor cylinder (its own file); the walls are known to no planner."""
    from coop_sim.plots import run_planner_circles

    scenario, out, _ = short_run
    circles = run_planner_circles(out, scenario)
    assert circles['leader'].shape == (0, 3)
    cylinder = next(o for o in scenario.obstacles if o.kind == 'cylinder')
    assert circles['follower'] == pytest.approx(np.array([[cylinder.x, cylinder.y, cylinder.radius_m + 0.12]]))


def test_velocity_figure_has_one_row_per_follower(short_run, tmp_path):
    import matplotlib.pyplot as plt

    from coop_sim.plots import velocity_plot

    _, out, _ = short_run
    d = dict(np.load(out / 'timeseries.npz'))
    d['com_follower2'] = d['com_follower'] + [0.0, 0.5, 0.0]
    d['delta_p_follower2'] = d['delta_p_follower']
    fig = velocity_plot(d)
    axes = fig.axes
    assert len(axes) == 8                                      # two followers, four panels each
    assert [a.get_title() for a in axes[::4]] == ['follower: forward (gait-cycle window)',
                                                  'follower2: forward (gait-cycle window)']
    labels = {line.get_label() for line in axes[0].lines}
    assert {'commanded (object)', 'object', 'follower CoM', 'commanded at the follower'} <= labels
    plt.close(fig)


def test_a_teleop_recording_is_plotted_against_its_commanded_twists(tmp_path):
    """An MCAP with gait states, the object pose and /leader/cmd_vel (a key pressed at 1 s, a turn at 2 s):
    series_from_recording holds the commanded twists and the reference they integrate to."""
    from geometry_msgs.msg import PoseStamped, Twist
    from rclpy.serialization import serialize_message

    from coop_control.task import reference_path
    from coop_msgs.msg import GaitState
    from coop_ros import mcap_io
    from coop_sim.recording_plots import recording_figures, series_from_recording

    path = tmp_path / 'teleop.mcap'
    with mcap_io.RecordingWriter(path) as writer:
        gait = writer.add_topic('/follower/gait_state', 'coop_msgs/msg/GaitState')
        pose = writer.add_topic('/object/pose', 'geometry_msgs/msg/PoseStamped')
        cmd = writer.add_topic('/leader/cmd_vel', 'geometry_msgs/msg/Twist')
        for k in range(300):
            ns = k * 10_000_000
            g, p = GaitState(), PoseStamped()
            for m in (g, p):
                m.header.stamp.sec, m.header.stamp.nanosec = divmod(ns, 1_000_000_000)
            g.com.x = p.pose.position.x = 0.1 * max(0.0, k * 0.01 - 1.0)
            p.pose.orientation.w = 1.0
            writer.write(gait, serialize_message(g), ns)
            writer.write(pose, serialize_message(p), ns)
            if k % 10 == 0:                        # the teleop republishes at 10 Hz
                twist = Twist()
                twist.linear.x = 0.1 if k >= 100 else 0.0
                twist.angular.z = 0.2 if k >= 200 else 0.0
                writer.write(cmd, serialize_message(twist), ns)
    series, steps = series_from_recording(path)
    t = series['t']
    assert str(series['reference_source']) == '/leader/cmd_vel'
    assert series['commanded_velocity'][t < 0.995] == pytest.approx(np.zeros((100, 3)))
    assert series['commanded_velocity'][t > 2.005][:, [0, 2]] == pytest.approx(np.tile([0.1, 0.2], (99, 1)))
    expected = reference_path([(0.0, 0.0, 0.0, 0.0), (1.0, 0.1, 0.0, 0.0), (2.0, 0.1, 0.0, 0.2)], t)
    assert series['reference'] == pytest.approx(expected, abs=1e-9)
    recording_figures(series, steps, tmp_path / 'plots', 'teleop.mcap')
    _png_ok(tmp_path / 'plots' / 'velocity.png', 10_000)
