"""Run metrics (ARCHITECTURE.md, ``metrics.json``), computed from logged time series. ROS-free."""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence

import numpy as np
from scipy.signal import savgol_filter
from scipy.spatial import ConvexHull

from coop_control.constants import GRAVITY_MPS2
from coop_control.obstacles import Obstacle
from coop_control.rotations import rotation_2d
from coop_control.task import Task
from coop_control.zmp import zmp_of_wrench
from coop_sim.scenario import Scenario

Reference = Scenario | Task
"""What a run is judged against: a scenario's leader profile, or a :class:`Task` of the commanded twists a
teleoperated run recorded (``Episode.reference_task``)."""


def percentiles_ms(samples_ms: Iterable[float],
                   names: tuple[str, ...] = ('p50', 'p90', 'p99', 'max')) -> dict[str, float]:
    """The named statistics (``pNN`` percentiles and ``max``) of a list of durations in ms (zeros when empty)."""
    values = np.asarray(list(samples_ms), dtype=float)
    if values.size == 0:
        return dict.fromkeys(names, 0.0)
    return {n: float(values.max() if n == 'max' else np.percentile(values, float(n[1:]))) for n in names}


def object_path_rmse_m(times_s: np.ndarray, object_xy: np.ndarray, scenario: Reference) -> float:
    """RMS planar distance between the object and the path integrated from the commanded profile."""
    ref = scenario.reference_path(times_s)[:, :2]
    return float(np.sqrt(np.mean(np.sum((object_xy - ref) ** 2, axis=1))))


def landing_steps_m(landed: np.ndarray, from_s: float, until_s: float) -> np.ndarray:
    """How far each foot landing within [from_s, until_s) lies from the same foot's previous landing (m; inf for a
    foot's first). ``landed``: rows (x, y, yaw, foot, t), as ``timeseries.npz`` ``landed_<agent>`` holds them."""
    landed = np.asarray(landed, dtype=float).reshape(-1, 5)
    out = []
    for k, row in enumerate(landed):
        if from_s <= row[4] < until_s:
            before = landed[:k][landed[:k, 3] == row[3]]
            out.append(float(np.hypot(*(row[:2] - before[-1, :2]))) if len(before) else np.inf)
    return np.array(out)


def rigid_point_reference_velocity(scenario: Reference, t_s: float, point_in_object: np.ndarray) -> np.ndarray:
    """World velocity of a point fixed in the reference object frame: v + omega x r."""
    x, y, yaw = scenario.reference_pose(t_s)
    vx, vy, wz = scenario.velocity_at(t_s)
    rotation = rotation_2d(yaw)
    v_world = rotation @ [vx, vy]
    r_world = rotation @ point_in_object
    return v_world + wz * np.array([-r_world[1], r_world[0]])


def rigid_point_reference_position(scenario: Reference, t_s: float, point_in_object: np.ndarray) -> np.ndarray:
    """World position of a point fixed in the reference object frame (object frame = world at t = 0)."""
    x, y, yaw = scenario.reference_pose(t_s)
    return np.array([x, y]) + rotation_2d(yaw) @ point_in_object


def follower_velocity_rmse_mps(
    times_s: np.ndarray,
    follower_xy: np.ndarray,
    scenario: Reference,
    follower_start_xy: np.ndarray,
    window_s: float = 1.0,
    skip_s: float = 3.0,
) -> float:
    """Follower base planar velocity averaged over each ``window_s`` vs the rigidly carried reference.

    The reference is the velocity of the follower's initial stance point carried with the reference
    object path (v + omega x r), averaged over the same window (i.e. its displacement over the window).
    """
    errors = []
    t0 = skip_s
    while t0 + window_s <= times_s[-1] + 1e-9:
        i0 = int(np.searchsorted(times_s, t0))
        i1 = min(int(np.searchsorted(times_s, t0 + window_s)), len(times_s) - 1)
        if i1 > i0:
            dt = times_s[i1] - times_s[i0]
            measured = (follower_xy[i1] - follower_xy[i0]) / dt
            reference = (rigid_point_reference_position(scenario, times_s[i1], follower_start_xy)
                         - rigid_point_reference_position(scenario, times_s[i0], follower_start_xy)) / dt
            errors.append(np.sum((measured - reference) ** 2))
        t0 += window_s
    return float(math.sqrt(np.mean(errors))) if errors else float('nan')


# ----------------------------------------------------------------------------------------------
# Whole-body tracking: realised vs commanded CoM acceleration, planned vs contact ZMP

SAVGOL_WINDOW_S = 0.21      # Savitzky-Golay window of the realised CoM acceleration (0.15-0.31 s agree)
SAVGOL_ORDER = 3
TRACKING_SKIP_S = 2.0       # tracking metrics use the samples with t > this (after the start transients)


def savgol_derivative(samples: np.ndarray, dt_s: float, order: int = 2, window_s: float = SAVGOL_WINDOW_S,
                      polyorder: int = SAVGOL_ORDER) -> np.ndarray:
    """The ``order``-th time derivative of uniformly sampled ``samples`` (along axis 0) by a Savitzky-Golay filter
    of ``window_s`` (rounded to an odd number of samples) and polynomial degree ``polyorder``."""
    samples = np.asarray(samples, dtype=float)
    n = int(round(window_s / dt_s)) | 1
    if n <= polyorder or samples.shape[0] < n:
        raise ValueError(f'a {window_s} s Savitzky-Golay window needs more than {polyorder} and at most '
                         f'{samples.shape[0]} samples of {dt_s} s, got {n}')
    return savgol_filter(samples, n, polyorder, deriv=order, delta=dt_s, axis=0, mode='interp')


def slope_r2(commanded: np.ndarray, realised: np.ndarray) -> tuple[float, float]:
    """Least-squares fit ``realised = slope * commanded + offset``: (slope, R^2); NaN when ``commanded`` is
    constant or there are fewer than 3 samples."""
    x, y = np.asarray(commanded, dtype=float), np.asarray(realised, dtype=float)
    if x.size < 3 or np.ptp(x) == 0.0:
        return math.nan, math.nan
    slope, offset = np.polyfit(x, y, 1)
    ss_tot = float(np.sum((y - y.mean()) ** 2))
    ss_res = float(np.sum((y - slope * x - offset) ** 2))
    return float(slope), (1.0 - ss_res / ss_tot) if ss_tot > 0 else math.nan


def com_acceleration_fit(times_s: np.ndarray, com_xy: np.ndarray, commanded_acc_xy: np.ndarray,
                         skip_s: float = TRACKING_SKIP_S, window_s: float = SAVGOL_WINDOW_S) -> dict[str, dict]:
    """``com_acc_slope`` and ``com_acc_r2`` (each ``{x, y}``): realised CoM acceleration (Savitzky-Golay second
    derivative of the ground-truth CoM, uniformly sampled at ``times_s``) against the commanded one (what the
    whole-body QP was asked for), over the samples with ``t > skip_s``."""
    times_s = np.asarray(times_s, dtype=float)
    nan_xy = {'x': math.nan, 'y': math.nan}
    if times_s.size < 2:
        return {'com_acc_slope': dict(nan_xy), 'com_acc_r2': dict(nan_xy)}
    dt_s = float(np.median(np.diff(times_s)))
    realised = savgol_derivative(np.asarray(com_xy, dtype=float)[:, :2], dt_s, 2, window_s)
    keep = times_s > skip_s
    fits = [slope_r2(np.asarray(commanded_acc_xy)[keep, k], realised[keep, k]) for k in range(2)]
    return {'com_acc_slope': {'x': fits[0][0], 'y': fits[1][0]}, 'com_acc_r2': {'x': fits[0][1], 'y': fits[1][1]}}


def contact_zmp_xy(foot_wrenches: np.ndarray, ground_z_m: float = 0.0) -> np.ndarray:
    """The ZMP of the sole contact wrenches of a robot (rows: one foot each, force then moment about the origin)."""
    return zmp_of_wrench(np.asarray(foot_wrenches, dtype=float).reshape(-1, 6).sum(axis=0), ground_z_m)


def zmp_tracking_rmse_m(times_s: np.ndarray, planned_xy: np.ndarray, contact_xy: np.ndarray,
                        skip_s: float = TRACKING_SKIP_S) -> float:
    """RMS planar distance between the planned ZMP and the contact ZMP over the samples with ``t > skip_s`` (and a
    contact ZMP)."""
    err = np.asarray(planned_xy, dtype=float)[:, :2] - np.asarray(contact_xy, dtype=float)[:, :2]
    keep = (np.asarray(times_s) > skip_s) & np.all(np.isfinite(err), axis=1)
    return float(np.sqrt(np.mean(np.sum(err[keep] ** 2, axis=1)))) if keep.any() else math.nan


OBSERVER_SKIP_S = 1.0      # observer_w_rmse_ratio uses the samples with t > this


def lip_disturbance_xy(mass_kg: float, eta_nominal: float, com_m: np.ndarray, com_acc_z_mps2: np.ndarray,
                       angular_momentum_rate: np.ndarray, hand_force_n: np.ndarray, hand_moment_nm: np.ndarray,
                       zmp_xy: np.ndarray, ground_z_m: float = 0.0) -> np.ndarray:
    """The true disturbance w of the perturbed LIP (eq. 2) with the nominal ``eta_nominal``: the second term of eq. (1),
    ``(S (n - L_dot)^xy + z_c f^xy) / (m z_c)``, plus what eq. (1)'s actual pendulum term has beyond the nominal one,
    ``((m (g + z_c'') - f^z) / (m z_c) - eta^2) (p_c - p_z)^xy`` (the paper lumps it into w). Rows are samples:
    ``com_m`` (N, 3), ``com_acc_z_mps2`` (N,), ``angular_momentum_rate`` (N, 3) L_dot about the CoM, the hands' total
    force f (N, 3) and moment n about the CoM (N, 3), the ZMP (N, 2) on the ground ``z = ground_z_m``. S rotates by
    -pi/2. Returns (N, 2)."""
    com, f = np.atleast_2d(com_m), np.atleast_2d(hand_force_n)
    moment = np.atleast_2d(hand_moment_nm) - np.atleast_2d(angular_momentum_rate)
    z_c = com[:, 2] - ground_z_m
    s_moment = np.stack([moment[:, 1], -moment[:, 0]], axis=1)
    pendulum = (mass_kg * (GRAVITY_MPS2 + np.asarray(com_acc_z_mps2)) - f[:, 2]) / (mass_kg * z_c) - eta_nominal**2
    return (pendulum[:, None] * (com[:, :2] - np.atleast_2d(zmp_xy))
            + (s_moment + z_c[:, None] * f[:, :2]) / (mass_kg * z_c[:, None]))


def observer_w_rmse_ratio(times_s: np.ndarray, w_hat_xy: np.ndarray, w_true_xy: np.ndarray,
                          skip_s: float = OBSERVER_SKIP_S) -> dict[str, float]:
    """``{x, y}``: RMSE of an estimate w_hat against the true w over the samples with ``t > skip_s`` (both finite),
    divided by the RMS of the true w there."""
    w_hat, w_true = np.asarray(w_hat_xy, dtype=float), np.asarray(w_true_xy, dtype=float)
    keep = (np.asarray(times_s) > skip_s) & np.all(np.isfinite(w_hat), axis=1) & np.all(np.isfinite(w_true), axis=1)
    out = {}
    for k, axis in enumerate('xy'):
        rms_true = float(np.sqrt(np.mean(w_true[keep, k] ** 2))) if keep.any() else 0.0
        rmse = float(np.sqrt(np.mean((w_hat[keep, k] - w_true[keep, k]) ** 2))) if keep.any() else math.nan
        out[axis] = rmse / rms_true if rms_true > 0 else math.nan
    return out


def tracking_metrics(times_s: np.ndarray, com_xy: np.ndarray, commanded_acc_xy: np.ndarray,
                     planned_zmp_xy: np.ndarray, contact_zmp: np.ndarray) -> dict:
    """``com_acc_slope``, ``com_acc_r2`` (:func:`com_acceleration_fit`) and ``zmp_tracking_rmse_m``."""
    out = com_acceleration_fit(times_s, com_xy, commanded_acc_xy)
    out['zmp_tracking_rmse_m'] = zmp_tracking_rmse_m(times_s, planned_zmp_xy, contact_zmp)
    return out


# ----------------------------------------------------------------------------------------------
# Clearance between foot footprints and obstacles


def rectangle_corners(x: float, y: float, yaw: float, length_m: float, width_m: float) -> np.ndarray:
    """4x2 corners of a rectangle centred at (x, y), rotated by yaw, counter-clockwise."""
    c, s = math.cos(yaw), math.sin(yaw)
    half = np.array([[1, 1], [-1, 1], [-1, -1], [1, -1]]) * [length_m / 2, width_m / 2]
    return half @ np.array([[c, s], [-s, c]]) + [x, y]


def _point_segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    ab = b - a
    t = float(np.clip(np.dot(p - a, ab) / max(np.dot(ab, ab), 1e-18), 0.0, 1.0))
    return float(np.linalg.norm(p - (a + t * ab)))


def _polygons_overlap(p: np.ndarray, q: np.ndarray) -> bool:
    """Separating-axis test for two convex polygons."""
    for poly in (p, q):
        for i in range(len(poly)):
            edge = poly[(i + 1) % len(poly)] - poly[i]
            axis = np.array([-edge[1], edge[0]])
            pp, qq = p @ axis, q @ axis
            if pp.max() < qq.min() or qq.max() < pp.min():
                return False
    return True


def polygon_distance(p: np.ndarray, q: np.ndarray) -> float:
    """Distance between two convex polygons; negative-free: 0 when they touch or overlap."""
    if _polygons_overlap(p, q):
        return 0.0
    best = math.inf
    for a, b in ((p, q), (q, p)):
        for v in a:
            for i in range(len(b)):
                best = min(best, _point_segment_distance(v, b[i], b[(i + 1) % len(b)]))
    return best


def footprint_clearance_m(footprint: np.ndarray, obstacle: Obstacle) -> float:
    """Distance from a foot footprint (4x2 corners) to an obstacle's surface; <= 0 means contact.

    For a cylinder the result is negative by the penetration depth of the circle into the footprint.
    """
    if obstacle.kind == 'cylinder':
        centre = np.array([obstacle.x, obstacle.y])
        inside = _point_in_convex(centre, footprint)
        d = min(_point_segment_distance(centre, footprint[i], footprint[(i + 1) % 4]) for i in range(4))
        return -(d + obstacle.radius_m) if inside else d - obstacle.radius_m
    box = rectangle_corners(obstacle.x, obstacle.y, obstacle.yaw_rad, obstacle.size_m[0], obstacle.size_m[1])
    return polygon_distance(footprint, box)


def _point_in_convex(p: np.ndarray, poly: np.ndarray) -> bool:
    signs = []
    for i in range(len(poly)):
        a, b = poly[i], poly[(i + 1) % len(poly)]
        signs.append((b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0]))
    return all(s >= 0 for s in signs) or all(s <= 0 for s in signs)


def support_margin_m(point_xy: np.ndarray, corners_xy: np.ndarray) -> float:
    """Signed distance (m) from ``point_xy`` to the edge of the convex hull of ``corners_xy``: positive inside
    (the distance to the nearest edge), negative outside (minus the largest distance beyond an edge's line)."""
    hull = ConvexHull(np.asarray(corners_xy, dtype=float))
    return float(-np.max(hull.equations[:, :2] @ np.asarray(point_xy, dtype=float) + hull.equations[:, 2]))


def min_obstacle_clearance_m(
    placements: Sequence[tuple[float, float, float]],
    obstacles: Sequence[Obstacle],
    foot_length_m: float,
    foot_width_m: float,
) -> float | None:
    """Smallest footprint-to-obstacle distance over every landed foot (x, y, yaw); None without obstacles."""
    if not obstacles or not placements:
        return None
    return min(
        footprint_clearance_m(rectangle_corners(x, y, yaw, foot_length_m, foot_width_m), o)
        for x, y, yaw in placements
        for o in obstacles
    )
