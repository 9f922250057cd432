"""A scenario in one process, without ROS: the same world, roles and metrics as the three-node run.

Each control period the world's sensors (with the scenario's wrist-force noise, drawn in the same
order as ``sim_node``) go to the leader's and the follower's role objects, and their joint commands
come back, exactly as over ROS in lockstep; the roles still share nothing but the world. Used for
fast development loops and Monte Carlo batches; ``scripts/run_scenario.sh`` is the real thing.
"""

from __future__ import annotations

import dataclasses
import pathlib
import sys
import time
from collections.abc import Callable

import numpy as np

from coop_control.agent import SensorData
from coop_control.carrier_role import CarrierRole
from coop_control.follower_config import load_follower_config
from coop_control.follower_planner import Obstacle
from coop_control.leader_role import LeaderRole
from coop_control.robot_model import RobotModel
from coop_sim.coop_world import CoopWorld, stance_distance_m
from coop_sim.episode import Episode
from coop_sim.scenario import Scenario


def build_roles(world: CoopWorld, follower_params: pathlib.Path | None = None) -> dict[str, CarrierRole]:
    """The roles the nodes build: the leader from the scenario's task, the follower from its own YAML."""
    robot: RobotModel = world.robot_model
    roles: dict[str, CarrierRole] = {}
    if 'leader' in world.agents:
        roles['leader'] = LeaderRole(robot, world.scenario.velocity_at, np.array([stance_distance_m(robot), 0.0]),
                                     lift=world.scenario.lift_at if world.scenario.leader.lift_profile else None,
                                     obstacles=[Obstacle(**o) for o in world.scenario.planner_map('leader')])
    roles['follower'] = load_follower_config(follower_params).role(robot)
    return roles


def sensor_data(world: CoopWorld, agent: str, wrenches: tuple[np.ndarray, np.ndarray], t_s: float) -> SensorData:
    """What the agent node builds from the sim's messages; ``t_s`` is the stamp (k * period, in ns)."""
    left, right = wrenches
    return dataclasses.replace(world.state(agent), t_s=t_s, wrist_force_n=np.array([left[:3], right[:3]]),
                               wrist_torque_nm=np.array([left[3:], right[3:]]))


def run_inprocess(scenario: Scenario, duration_s: float | None = None, out: pathlib.Path | None = None,
                  follower_params: pathlib.Path | None = None, progress_s: float = 0.0,
                  on_tick: Callable[[CoopWorld, dict], None] | None = None,
                  configure: Callable[[dict[str, CarrierRole]], None] | None = None) -> dict:
    """Run ``scenario`` to its end (or a fall, or a lost grasp); returns the metrics (and saves them to ``out``).

    ``configure(roles)`` may change the role objects before the first tick; ``on_tick(world, outputs)``
    sees every tick's :class:`~coop_control.carrier_role.RoleOutput` per agent.
    """
    world = CoopWorld(scenario)
    roles = build_roles(world, follower_params)
    if configure is not None:
        configure(roles)
    episode = Episode(world)
    dt = world.control_period_s
    steps = int(round((duration_s if duration_s is not None else scenario.duration_s) / dt))
    wall0 = time.monotonic()
    next_progress = progress_s
    last_sensor_t: dict[str, float] = {}
    for k in range(steps):
        t_stamp = int(round(k * dt * 1e9)) / 1e9    # as sim_node stamps (integer ns), not the summed MuJoCo time
        episode.record()
        wrenches = {a: world.noisy_wrist_wrenches(a) for a in world.agents}
        started = world.apply_faults()
        if 'leader_crash' in started:
            roles.pop('leader', None)
            world.hold_servos('leader')             # its drives hold where the joints are
        outputs = {}
        for agent, role in roles.items():
            t0 = time.perf_counter()
            fault = world.sensor_fault(agent)
            if fault == 'dropout':                   # as the node: ticks on the clock once its input is stale
                last = last_sensor_t.get(agent, -np.inf)
                out_k = role.tick_without_sensors(t_stamp) if t_stamp - last > role.gate.params.stale_after_s else None
            else:
                if fault == 'nan':
                    wrenches[agent] = (np.full(6, np.nan), np.full(6, np.nan))
                last_sensor_t[agent] = t_stamp
                out_k = role.tick(sensor_data(world, agent, wrenches[agent], t_stamp))
            if out_k is None:
                continue
            c = out_k.tick.command
            world.apply_command(agent, c)
            if out_k.open_hands:
                world.release_grasp(agent)
            t = out_k.tick
            episode.report(agent, world.time_s, (t.mpc_ms, out_k.footstep_ms, t.wbc_ms,
                                                 (time.perf_counter() - t0) * 1e3), out_k.delta_p_xy,
                           out_k.status, out_k.rejected_inputs, out_k.solver_failures)
            outputs[agent] = out_k
        if on_tick is not None:
            on_tick(world, outputs)
        world.step()
        if episode.check_end() is not None:
            break
        if progress_s and world.time_s + 1e-9 >= next_progress:
            wall = time.monotonic() - wall0
            print(f'sim t={world.time_s:6.2f} s  realtime factor {world.time_s / max(wall, 1e-9):.2f}',
                  file=sys.stderr, flush=True)
            next_progress += progress_s
    episode.record()
    metrics = episode.metrics(time.monotonic() - wall0, mode='inprocess')
    if out is not None:
        episode.save(out, metrics)
    return metrics
