"""The measurements of one control tick and the gate that keeps bad ones out of the controllers.

:class:`SensorData` is what a robot (or the simulator) gives each tick: joint encoders, floating-base
odometry, the two wrist and the two sole force/torque sensors. :func:`q_from_sensors` is the one conversion of those
fields to Pinocchio's free-flyer ``(q, v)``. :class:`InputGate` sits before every controller:
non-finite or implausible values are rejected and counted, the last good value is held, and a
stream that has not delivered anything new for ``stale_after_s`` is reported stale so that the
agent stops stepping and holds balance.
"""

from __future__ import annotations

import copy
import dataclasses
import math
from typing import Any

import numpy as np
import pinocchio as pin

from coop_control.params import Params, require_positive


@dataclasses.dataclass
class SensorData:
    """What a real robot (or the sim) gives each tick (``coop_sim.world.RobotState`` extends it with ground truth)."""

    t_s: float
    joint_positions: np.ndarray             # RobotModel.joint_names order
    joint_velocities: np.ndarray
    base_position_m: np.ndarray
    base_quat_xyzw: np.ndarray
    base_linear_velocity_mps: np.ndarray    # world frame
    base_angular_velocity_rps: np.ndarray   # base frame
    wrist_force_n: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros((2, 3)))
    wrist_torque_nm: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros((2, 3)))
    # sole force/torque sensors (left, right): the ground's wrench on each sole in the sole frame, torque about the
    # sole frame's origin (as the HRP-4's ankle sensors give it); NaN: the robot has none
    sole_force_n: np.ndarray = dataclasses.field(default_factory=lambda: np.full((2, 3), np.nan))
    sole_torque_nm: np.ndarray = dataclasses.field(default_factory=lambda: np.full((2, 3), np.nan))


def q_from_sensors(sensors: Any) -> tuple[np.ndarray, np.ndarray]:
    """Pinocchio free-flyer ``(q, v)`` from the :class:`SensorData` fields of ``sensors``.

    ``q = (base position, base quaternion xyzw, joints)``; ``v = (base linear velocity, base angular
    velocity, joint velocities)`` with both base velocities in the base frame (the sensors give the
    linear one in the world frame).
    """
    qb = np.asarray(sensors.base_quat_xyzw, dtype=float)
    R = pin.Quaternion(qb[3], qb[0], qb[1], qb[2]).toRotationMatrix()
    q = np.concatenate([sensors.base_position_m, qb, sensors.joint_positions])
    v = np.concatenate([R.T @ np.asarray(sensors.base_linear_velocity_mps), sensors.base_angular_velocity_rps,
                        sensors.joint_velocities])
    return q, v


@dataclasses.dataclass(frozen=True)
class InputGateParams(Params):
    """Plausibility limits of the measurements (beyond them a value is rejected as a sensor fault)."""

    max_wrist_force_n: float = 400.0
    max_wrist_torque_nm: float = 60.0
    max_joint_velocity_rps: float = 40.0
    max_base_speed_mps: float = 5.0
    stale_after_s: float = 0.1

    def validate(self) -> None:
        require_positive(self, 'max_wrist_force_n', 'max_wrist_torque_nm', 'max_joint_velocity_rps',
                         'max_base_speed_mps', 'stale_after_s')


class InputGate:
    """Rejects non-finite or implausible measurements, holds the last good ones, detects stale streams.

    Channels: ``wrench_left``, ``wrench_right`` (6-vectors) and ``state`` (joints + base). Each
    :meth:`filter` call returns the frame to use, with rejected channels replaced by their last good
    value; ``rejected`` counts every rejected channel value since start.
    """

    CHANNELS = ('state', 'wrench_left', 'wrench_right')
    STATE_FIELDS = ('joint_positions', 'joint_velocities', 'base_position_m', 'base_quat_xyzw',
                    'base_linear_velocity_mps', 'base_angular_velocity_rps')

    def __init__(self, params: InputGateParams | None = None):
        self.params = params or InputGateParams()
        self.rejected = 0
        self.rejected_by_channel = dict.fromkeys(self.CHANNELS, 0)
        self._last_good_state: dict[str, np.ndarray] | None = None
        self._last_good_wrench = np.zeros((2, 6))
        self._last_good_t = dict.fromkeys(self.CHANNELS, -np.inf)

    def _wrench_ok(self, w: list[float]) -> bool:
        """A wrench (force, torque: 6 floats) finite and within the plausibility limits."""
        p = self.params
        if not all(math.isfinite(x) for x in w):
            return False
        fx, fy, fz, tx, ty, tz = w
        return (math.sqrt(fx * fx + fy * fy + fz * fz) <= p.max_wrist_force_n
                and math.sqrt(tx * tx + ty * ty + tz * tz) <= p.max_wrist_torque_nm)

    def _state_ok(self, f: SensorData) -> bool:
        p = self.params
        arrays = [np.asarray(getattr(f, k), dtype=float).ravel() for k in self.STATE_FIELDS]
        if not all(a.size for a in arrays) or not np.isfinite(np.concatenate(arrays)).all():
            return False
        vx, vy, vz = arrays[4].tolist()
        qx, qy, qz, qw = arrays[3].tolist()
        return (float(np.abs(arrays[1]).max()) <= p.max_joint_velocity_rps
                and math.sqrt(vx * vx + vy * vy + vz * vz) <= p.max_base_speed_mps
                and 0.9 < math.sqrt(qx * qx + qy * qy + qz * qz + qw * qw) < 1.1)

    def _reject(self, channel: str) -> None:
        self.rejected += 1
        self.rejected_by_channel[channel] += 1

    def filter(self, frame: SensorData) -> SensorData | None:
        """The frame with bad channels replaced by the last good value; None while no good state exists yet."""
        out = copy.copy(frame)          # the same fields (the channels replaced below are new arrays)
        if self._state_ok(frame):
            self._last_good_state = {k: np.asarray(getattr(frame, k), dtype=float) for k in self.STATE_FIELDS}
            self._last_good_t['state'] = frame.t_s
        else:
            self._reject('state')
            if self._last_good_state is None:
                return None
            for k, v in self._last_good_state.items():
                setattr(out, k, v)
        force = np.array(frame.wrist_force_n, dtype=float).reshape(2, 3)
        torque = np.array(frame.wrist_torque_nm, dtype=float).reshape(2, 3)
        forces, torques = force.tolist(), torque.tolist()
        for k, channel in enumerate(('wrench_left', 'wrench_right')):
            w = forces[k] + torques[k]
            if self._wrench_ok(w):
                self._last_good_wrench[k] = w
                self._last_good_t[channel] = frame.t_s
            else:
                self._reject(channel)
                force[k], torque[k] = self._last_good_wrench[k, :3], self._last_good_wrench[k, 3:]
        out.wrist_force_n, out.wrist_torque_nm = force, torque
        return out

    def held_frame(self, t_s: float, template: SensorData) -> SensorData | None:
        """No new data at ``t_s`` (a dropped stream): the last good values, without refreshing their age."""
        if self._last_good_state is None:
            return None
        out = dataclasses.replace(template, t_s=t_s)
        for k, v in self._last_good_state.items():
            setattr(out, k, v)
        out.wrist_force_n = self._last_good_wrench[:, :3].copy()
        out.wrist_torque_nm = self._last_good_wrench[:, 3:].copy()
        return out

    def state_held(self, t_s: float) -> bool:
        """True when the robot state given at ``t_s`` is an older good one (this tick's was missing or rejected)."""
        return self._last_good_t['state'] < t_s - 1e-9

    def stale(self, t_s: float) -> bool:
        """True when some channel has had no good value for longer than ``stale_after_s``."""
        limit = self.params.stale_after_s
        return any(t_s - self._last_good_t[c] > limit for c in self.CHANNELS)
