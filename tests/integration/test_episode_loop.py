"""The episode loop on the real world, through a transport that answers every tick with a fixed stand command."""

from __future__ import annotations

import numpy as np

from coop_control.wbc import ServoCommand
from coop_sim.coop_world import CoopWorld
from coop_sim.episode_loop import AgentCommand, EpisodeLoop
from coop_sim.scenario import parse_scenario

STAND_KP = 150.0


def _scenario(*faults: dict, leader: str = 'human', duration: float = 0.3):
    return parse_scenario({
        'name': 'loop', 'duration': duration, 'object': {'kind': 'table', 'mass': 10.0},
        'leader': {'kind': leader, 'velocity_profile': [[0.0, 0.0, 0.0, 0.0]]}, 'faults': list(faults),
    })


class StandTransport:
    """Records what each tick sends and every fault; answers with a stiff hold of the standing posture."""

    def __init__(self, world: CoopWorld):
        self.world = world
        self.started_wall_s = None
        self.stop_reason = None
        self.sent: list[dict] = []
        self.events = []
        names = world.robot_model.joint_names
        n = len(names)
        q = world.robot_model.q_standing[7:]
        self.command = AgentCommand(ServoCommand(names, q.copy(), np.zeros(n), np.zeros(n), np.full(n, STAND_KP),
                                                 np.full(n, 5.0)))

    def start(self, loop) -> None:
        pass

    def fault(self, event) -> None:
        self.events.append(event)

    def send(self, k, stamp_ns, sensors) -> None:
        pass

    def exchange(self, k, stamp_ns, sensors):
        self.sent.append(sensors)
        return dict.fromkeys(self.world.agents, self.command)

    def finish(self) -> dict:
        return {}


def _run(scenario) -> tuple[EpisodeLoop, StandTransport]:
    world = CoopWorld(scenario)
    transport = StandTransport(world)
    loop = EpisodeLoop(world, transport)
    loop.run()
    return loop, transport


def test_a_faulted_sensor_stream_does_not_shift_the_wrist_noise_of_later_ticks():
    _, clean = _run(_scenario())
    _, faulted = _run(_scenario({'t': 0.05, 'kind': 'sensor_dropout', 'agent': 'follower', 'duration': 0.05},
                                {'t': 0.15, 'kind': 'wrench_nan', 'agent': 'follower', 'duration': 0.05}))
    dropped = [k for k, s in enumerate(faulted.sent) if 'follower' not in s]
    assert dropped == list(range(5, 10))
    nan = [k for k, s in enumerate(faulted.sent) if 'follower' in s and np.isnan(s['follower'].wrist_force_n).all()]
    assert nan == list(range(15, 20))
    for k in (4, 12, 25):         # the noise is drawn every tick whatever the faults: the same draws after them
        np.testing.assert_array_equal(clean.sent[k]['follower'].wrist_force_n,
                                      faulted.sent[k]['follower'].wrist_force_n)
    assert clean.sent[25]['follower'].t_s == 0.25                       # stamped k * period, not the summed time


def test_a_crashed_agent_holds_where_it_is_and_its_commands_are_no_longer_applied():
    loop, transport = _run(_scenario({'t': 0.1, 'kind': 'leader_crash'}, leader='robot'))
    assert [(e.kind, e.crashes) for e in transport.events] == [('leader_crash', 'leader')]
    assert loop.crashed == {'leader'}
    held = loop.world.last_commands['leader']
    assert (held.kp == 300.0).all()                                    # the drives' own hold, not the stand command
    assert (loop.world.last_commands['follower'].kp == STAND_KP).all()
    assert 'leader' in transport.sent[-1]                               # its sensors are still published


def test_a_follower_crash_holds_the_follower_and_a_block_is_an_event_naming_the_follower_and_its_end():
    loop, transport = _run(_scenario({'t': 0.1, 'kind': 'follower_crash', 'agent': 'follower'},
                                     {'t': 0.05, 'kind': 'follower_blocked', 'agent': 'follower', 'duration': 0.5},
                                     leader='robot'))
    assert [(e.kind, e.crashes, e.blocks) for e in transport.events] == [
        ('follower_blocked', None, 'follower'), ('follower_crash', 'follower', None)]
    assert abs(transport.events[0].until_s - 0.55) < 1e-9
    assert transport.events[0].text() == 'follower_blocked follower 0.550000'
    assert loop.crashed == {'follower'}
    assert (loop.world.last_commands['follower'].kp == 300.0).all()     # the drives' own hold
    assert (loop.world.last_commands['leader'].kp == STAND_KP).all()
