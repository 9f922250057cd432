"""Run metrics (ARCHITECTURE.md, ``metrics.json``), computed from logged time series. ROS-free."""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence

import numpy as np

from coop_control.obstacles import Obstacle
from coop_control.rotations import rotation_2d
from coop_control.task import Task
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
