"""A scenario in one process, without ROS: the same world, roles, loop and metrics as the three-node run.

:class:`InProcessTransport` hands each tick's sensors (the loop draws the wrist noise in the same order
for both transports) straight to the role objects, as the agent nodes do with the sim's messages, and
returns their joint commands, exactly as over ROS in lockstep; the roles still share nothing but the
world. Used for fast development loops and Monte Carlo batches; ``scripts/run_scenario.sh`` is the real
thing.
"""

from __future__ import annotations

import pathlib
import time
from collections.abc import Callable

import numpy as np

from coop_control.carrier_role import CarrierRole, RoleOutput
from coop_control.constants import NS_PER_S
from coop_control.follower_config import load_follower_config
from coop_control.leader_role import LeaderRole
from coop_control.robot_model import RobotModel
from coop_control.sensors import SensorData
from coop_sim.agent_files import follower_config, leader_params
from coop_sim.coop_world import CoopWorld
from coop_sim.episode import Episode
from coop_sim.episode_loop import AgentCommand, EpisodeLoop, stderr_line
from coop_sim.faults import FaultEvent
from coop_sim.scenario import Scenario


def build_roles(world: CoopWorld, follower_params: pathlib.Path | None = None) -> dict[str, CarrierRole]:
    """The roles the nodes build: the leader from the scenario's task, every follower from its own parameter
    file (``follower_params`` for all of them, or the one the launcher writes for each)."""
    robot: RobotModel = world.robot_model
    scenario = world.scenario
    roles: dict[str, CarrierRole] = {}
    if 'leader' in world.agents:
        params = leader_params(scenario, robot)
        roles['leader'] = LeaderRole(robot, params.task.velocity_at, params.stance_in_object_xy,
                                     lift=params.task.lift_at if params.task.lift_profile else None,
                                     obstacles=params.obstacles, feel=params.feel)
    for name in world.followers:
        config = load_follower_config(follower_params) if follower_params is not None else follower_config(scenario,
                                                                                                           name)
        roles[name] = config.role(robot)
    return roles


class InProcessTransport:
    """The role objects called directly, as the agent nodes call them (:mod:`coop_ros.agent_node`)."""

    def __init__(self, roles: dict[str, CarrierRole]):
        self.roles = roles
        self.episode: Episode | None = None
        self.outputs: dict[str, RoleOutput] = {}      # this tick's output of every agent that answered
        self.started_wall_s: float | None = None
        self.stop_reason: str | None = None
        self._last_sensor_t: dict[str, float] = {}
        self.loop: EpisodeLoop | None = None

    def start(self, loop: EpisodeLoop) -> None:
        self.episode = loop.episode        # where each tick's own report goes
        self.loop = loop

    def fault(self, event: FaultEvent) -> None:
        if event.crashes is not None:
            self.roles.pop(event.crashes, None)        # a crashed agent ticks no more
        if event.blocks is not None and event.blocks in self.roles:
            self.roles[event.blocks].block(event.t_s, event.until_s)   # as its node does on its fault topic

    def _tick(self, agent: str, role: CarrierRole, t_s: float, sensors: SensorData | None) -> RoleOutput | None:
        """As the node: a dropped sensor stream ticks on the clock once the input is stale."""
        if sensors is None:
            last = self._last_sensor_t.get(agent, -np.inf)
            return role.tick_without_sensors(t_s) if t_s - last > role.gate.params.stale_after_s else None
        if sensors.t_s < self._last_sensor_t.get(agent, -np.inf):
            return None                    # older than the input it used: never used after a newer one
        self._last_sensor_t[agent] = sensors.t_s
        return role.tick(sensors)

    def send(self, k: int, stamp_ns: int, sensors: dict[str, SensorData]) -> None:
        """Nothing to send: :meth:`exchange` calls the roles."""

    def exchange(self, k: int, stamp_ns: int, sensors: dict[str, SensorData]) -> dict[str, AgentCommand]:
        t_s = stamp_ns / NS_PER_S
        commands, self.outputs = {}, {}
        network = self.loop.network if self.loop is not None else None
        for agent, role in self.roles.items():
            ticks = []                                 # (stamp it answers, the role's tick)
            if network is None:
                data = sensors.get(agent)
                stamp = int(round(data.t_s * NS_PER_S)) if data is not None else stamp_ns
                ticks.append((stamp, lambda a=agent, r=role, d=data: self._tick(a, r, t_s, d)))
            else:                                      # as the node's control timer (coop_sim.network)
                if agent in network.held_now:
                    held_ns = network.held_now[agent]
                    ticks.append((held_ns, lambda r=role, h=held_ns: r.tick_without_sensors(h / NS_PER_S)))
                if agent in sensors:
                    data = sensors[agent]
                    ticks.append((int(round(data.t_s * NS_PER_S)), lambda r=role, d=data: r.tick(d)))
            for stamp, tick in ticks:
                t0 = time.perf_counter()
                out = tick()
                if out is None:                        # no command: the servos hold the last one
                    continue
                commands[agent] = AgentCommand(out.tick.command, out.open_hands, stamp)
                t = out.tick
                self.episode.report(agent, self.episode.world.time_s,
                                    (t.mpc_ms, out.footstep_ms, t.wbc_ms, (time.perf_counter() - t0) * 1e3),
                                    out.delta_p_xy, out.status, out.rejected_inputs, out.solver_failures,
                                    t.com_acceleration_ref_mps2[:2], t.zmp_ref_xy, t.w_hat_xy, t.mpc_state)
                self.outputs[agent] = out
        return commands

    def finish(self) -> dict:
        return {'mode': 'inprocess'}


def inprocess_loop(scenario: Scenario, duration_s: float | None = None, follower_params: pathlib.Path | None = None,
                   progress_s: float = 0.0, on_tick: Callable[[CoopWorld, dict], None] | None = None,
                   configure: Callable[[dict[str, CarrierRole]], None] | None = None,
                   mpc_state: str | None = None) -> EpisodeLoop:
    """The episode loop of ``scenario`` over the in-process transport, ready to :meth:`~EpisodeLoop.run`;
    ``mpc_state``: every robot agent's :attr:`~coop_control.agent.AgentParams.mpc_state` (None: their default)."""
    world = CoopWorld(scenario)
    roles = build_roles(world, follower_params)
    for role in roles.values() if mpc_state else ():
        role.agent.set_mpc_state(mpc_state)
    if configure is not None:
        configure(roles)
    transport = InProcessTransport(roles)
    after_apply = (lambda: on_tick(world, transport.outputs)) if on_tick is not None else None
    return EpisodeLoop(world, transport, duration_s, progress_s, stderr_line if progress_s else None, after_apply)


def run_inprocess(scenario: Scenario, duration_s: float | None = None, out: pathlib.Path | None = None,
                  follower_params: pathlib.Path | None = None, progress_s: float = 0.0,
                  on_tick: Callable[[CoopWorld, dict], None] | None = None,
                  configure: Callable[[dict[str, CarrierRole]], None] | None = None,
                  mpc_state: str | None = None) -> dict:
    """Run ``scenario`` to its end (or a fall, or a lost grasp); returns the metrics (and saves them to ``out``).

    The follower is the one the launcher starts: ``follower_params``, or the file written from the scenario
    (:func:`coop_sim.agent_files.follower_params`). ``configure(roles)`` may change the role objects before the
    first tick; ``on_tick(world, outputs)`` sees every tick's :class:`~coop_control.carrier_role.RoleOutput` per agent.
    """
    loop = inprocess_loop(scenario, duration_s, follower_params, progress_s, on_tick, configure, mpc_state)
    return loop.run(out)
