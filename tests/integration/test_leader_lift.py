"""The leader's lift profile (Simulation 4): its hands' rest positions rise and the object really goes up."""

from __future__ import annotations

import numpy as np

from coop_sim.inprocess import run_inprocess
from coop_sim.scenario import parse_scenario


def _scenario(lift):
    data = {'name': 'lift_test', 'duration': 2.0, 'object': {'kind': 'bar'},
            'leader': {'velocity_profile': [[0.0, 0.0, 0.0, 0.0]]}}
    if lift:
        data['leader']['lift_profile'] = lift
    return parse_scenario(data)


def test_lift_profile_raises_the_leader_hands_and_the_object():
    roles = {}
    z = []
    scenario = _scenario([[0.0, 0.0], [0.5, 0.0], [1.5, 0.08]])
    m = run_inprocess(scenario, 2.0, configure=roles.update,
                      on_tick=lambda world, _: z.append(world.object_pose()[0][2]))
    assert m['completed'], m['end_reason']
    leader = roles['leader']
    assert leader.lift.offset_m == 0.08
    for k, hand in enumerate(leader.hands):
        assert np.isclose(hand.r_ref[2], leader.r_ref_local[k][2] + 0.08)
    # the arms push: the load the WBC expects grew (the hands sag under the follower's grip otherwise)
    base = leader.measured_load_n if leader.measured_load_n is not None else leader._nominal_hand_force_z
    assert np.all(leader.nominal_hand_force_world[:, 2] < base)
    # with the follower's default (stiff, K_z = 100) admittance the bar pivots about the follower's hands:
    # its centre rises by at least a quarter of the lift within the 2 s
    assert z[-1] - z[0] > 0.02


def test_without_a_lift_profile_the_leader_carries_the_nominal_load():
    roles = {}
    run_inprocess(_scenario(None), 0.5, configure=roles.update)
    leader = roles['leader']
    assert leader.lift.profile is None and leader.lift.offset_m == 0.0
    base = leader.measured_load_n if leader.measured_load_n is not None else leader._nominal_hand_force_z
    assert np.allclose(leader.nominal_hand_force_world[:, 2], base)
