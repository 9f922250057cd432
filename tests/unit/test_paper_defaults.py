"""The default parameters are the paper's (Sect. VII, "Except when noted, the following parameters are used").

The numbers below are copied from the paper, not from the code, so a changed default fails here.
"""

from __future__ import annotations

import pytest

from coop_control.admittance import FOLLOWER_ADMITTANCE, LEADER_ADMITTANCE, AdmittanceParams
from coop_control.constants import CONTROL_PERIOD_S
from coop_control.filters import LowPassParams
from coop_control.follower_planner import FollowerPlannerParams
from coop_control.footstep import GaitParams
from coop_control.ismpc import MpcParams
from coop_control.lip import LipParams

# Sect. VII: M = diag{5, 5, 5} kg for both roles; K^L = diag{500, 500, 500} N/m, C^L = diag{200, 200, 200} N s/m;
# K^F = diag{20, 20, 100} N/m, C^F = diag{50, 50, 150} N s/m
PAPER_MASS_KG = (5.0, 5.0, 5.0)
PAPER_LEADER_STIFFNESS_NPM = (500.0, 500.0, 500.0)
PAPER_LEADER_DAMPING_NSPM = (200.0, 200.0, 200.0)
PAPER_FOLLOWER_STIFFNESS_NPM = (20.0, 20.0, 100.0)
PAPER_FOLLOWER_DAMPING_NSPM = (50.0, 50.0, 150.0)
# Sect. VII: T_step = 0.6 s, F = 10, delta = 0.01 s, C = 166, d_z,x = d_z,y = 0.07 m, alpha = 10^3
PAPER_T_STEP_S = 0.6
PAPER_F = 10
PAPER_DELTA_S = 0.01
PAPER_C = 166
PAPER_D_Z_M = (0.07, 0.07)
PAPER_ALPHA = 1e3
# Sect. VII: d_a,x = 0.4 m, d_a,y = 0.1 m, ell = 0.2 m; k_p = (1, 1.2), k_d = (0.1, 0.15), k_i = (0.1, 0.05);
# m = 38 kg, z_c = 0.75 m (HRP-4)
PAPER_D_A_M = (0.4, 0.1)
PAPER_ELL_M = 0.2
PAPER_KP, PAPER_KD, PAPER_KI = (1.0, 1.2), (0.1, 0.15), (0.1, 0.05)
PAPER_MASS_ROBOT_KG, PAPER_COM_HEIGHT_M = 38.0, 0.75
# Sect. VII, footnote 3: force measurements low-pass filtered with a cutoff frequency of 3.18 Hz
PAPER_FORCE_CUTOFF_HZ = 3.18


def test_admittance_of_both_roles():
    assert LEADER_ADMITTANCE.mass_kg == pytest.approx(PAPER_MASS_KG)
    assert LEADER_ADMITTANCE.stiffness_npm == pytest.approx(PAPER_LEADER_STIFFNESS_NPM)
    assert LEADER_ADMITTANCE.damping_nspm == pytest.approx(PAPER_LEADER_DAMPING_NSPM)
    assert FOLLOWER_ADMITTANCE.mass_kg == pytest.approx(PAPER_MASS_KG)
    assert FOLLOWER_ADMITTANCE.stiffness_npm == pytest.approx(PAPER_FOLLOWER_STIFFNESS_NPM)
    assert FOLLOWER_ADMITTANCE.damping_nspm == pytest.approx(PAPER_FOLLOWER_DAMPING_NSPM)
    assert AdmittanceParams() == FOLLOWER_ADMITTANCE       # a bare AdmittanceParams is the follower's


def test_mpc_and_gait():
    mpc, gait = MpcParams(), GaitParams()
    assert mpc.zmp_centre_weight == pytest.approx(PAPER_ALPHA)
    assert (mpc.zmp_box_x_m, mpc.zmp_box_y_m) == pytest.approx(PAPER_D_Z_M)
    assert mpc.horizon_samples == PAPER_C
    assert CONTROL_PERIOD_S == pytest.approx(PAPER_DELTA_S)
    assert CONTROL_PERIOD_S == pytest.approx(PAPER_DELTA_S)          # "The simulation runs at a 100 Hz"
    assert gait.planned_steps == PAPER_F
    assert gait.step_duration_s == pytest.approx(PAPER_T_STEP_S)
    assert gait.step_width_m == pytest.approx(PAPER_ELL_M)
    # Sect. VI: C <= P = F T_step / delta
    assert PAPER_C <= PAPER_F * PAPER_T_STEP_S / PAPER_DELTA_S


def test_follower_planner_lip_and_force_filter():
    planner, lip = FollowerPlannerParams(), LipParams()
    assert LowPassParams().cutoff_hz == pytest.approx(PAPER_FORCE_CUTOFF_HZ)
    assert planner.limits.step_region_m == pytest.approx(PAPER_D_A_M)
    assert (planner.kp, planner.kd, planner.ki) == (pytest.approx(PAPER_KP), pytest.approx(PAPER_KD),
                                                    pytest.approx(PAPER_KI))
    assert (lip.mass_kg, lip.com_height_m) == pytest.approx((PAPER_MASS_ROBOT_KG, PAPER_COM_HEIGHT_M))
