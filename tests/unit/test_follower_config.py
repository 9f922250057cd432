"""The follower's own file: its whole-body QP overrides reach its QP over the weights of either MPC state."""

from __future__ import annotations

import pytest

from coop_control.agent import wbc_params_for
from coop_control.follower_config import load_follower_config
from coop_control.params import ParameterError
from coop_control.robot_model import load_robot


def test_the_files_wbc_overrides_are_set_over_the_weights_of_either_mpc_state(tmp_path):
    path = tmp_path / 'follower_params.yaml'
    path.write_text('wbc: {w_hand: 200}\n')
    config = load_follower_config(path)
    assert config.wbc == {'w_hand': 200.0}
    agent = config.role(load_robot()).agent
    for mode in ('observer', 'reference'):
        agent.set_mpc_state(mode)
        assert agent.wbc.p == wbc_params_for(mode).replace(w_hand=200.0), mode
    assert wbc_params_for('observer').w_com != wbc_params_for('reference').w_com     # the modes' own weights differ


@pytest.mark.parametrize(('text', 'key'), [('wbc: {w_hands: 1}', 'wbc.w_hands'), ('wbc: {w_hand: -1}', 'wbc.w_hand'),
                                            ('wbc: [1, 2]', 'wbc')])
def test_a_bad_wbc_override_names_its_key(tmp_path, text, key):
    path = tmp_path / 'follower_params.yaml'
    path.write_text(text + '\n')
    with pytest.raises(ParameterError) as info:
        load_follower_config(path)
    assert info.value.key == key
