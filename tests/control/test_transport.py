"""Transport controller (Eqs. 7-9) and coverage bound (Eq. 12) on literal numbers."""

import math

import numpy as np
import pytest

from glovla.control import (
    TransportConfig,
    controller_action,
    coverage_bound,
    covers,
    handoff_position,
    in_handoff_set,
)


def test_handoff_position_adds_the_offset_to_the_center():
    np.testing.assert_allclose(handoff_position([0.1, 0.2, 0.3], [0.0, -0.05, 0.10]), [0.1, 0.15, 0.4])


def test_config_offsets_are_rho_then_height():
    cfg = TransportConfig(rho_o=(0.01, -0.02), z_g=0.12, rho_b=(0.03, 0.04), z_p=0.2)
    np.testing.assert_array_equal(cfg.delta_o(), [0.01, -0.02, 0.12])
    np.testing.assert_array_equal(cfg.delta_b(), [0.03, 0.04, 0.2])
    for d in (TransportConfig().delta_o(), TransportConfig().delta_b()):  # default: straight above c_hat
        assert d.shape == (3,) and d[0] == d[1] == 0.0 and d[2] > 0


def test_controller_clips_each_axis_independently():
    # error (0.2, -0.01, -0.5) m; / 0.05 m -> (4, -0.2, -10) -> clip -> (1, -0.2, -1)
    a = controller_action([0.2, -0.01, 0.0], [0.0, 0.0, 0.5], K_p=1.0, S=0.05, gripper_open=True)
    assert a.shape == (7,)
    np.testing.assert_allclose(a, [1.0, -0.2, -1.0, 0.0, 0.0, 0.0, -1.0])


def test_controller_gain_scales_the_command():
    a = controller_action([0.01, 0.0, -0.005], [0.0, 0.0, 0.0], K_p=2.0, S=0.05, gripper_open=False)
    np.testing.assert_allclose(a, [0.4, 0.0, -0.2, 0.0, 0.0, 0.0, 1.0])


def test_controller_gripper_is_open_minus_one_and_closed_plus_one():
    assert controller_action([0, 0, 0], [0, 0, 0], 1.0, 0.05, gripper_open=True)[6] == -1.0
    assert controller_action([0, 0, 0], [0, 0, 0], 1.0, 0.05, gripper_open=False)[6] == 1.0


def test_controller_at_the_target_commands_no_motion():
    a = controller_action([0.3, 0.1, 0.9], [0.3, 0.1, 0.9], 1.0, 0.05, gripper_open=True)
    np.testing.assert_array_equal(a[:6], np.zeros(6))


def test_handoff_set_boundary_is_inclusive():
    # ||(0.375, 0.5, 0)|| = 0.625 exactly in binary floating point.
    assert in_handoff_set([0.375, 0.5, 0.0], [0.0, 0.0, 0.0], epsilon=0.625)
    assert not in_handoff_set([0.375, 0.5, 0.0], [0.0, 0.0, 0.0], epsilon=0.624)
    assert in_handoff_set([1.0, 1.0, 1.0], [1.0, 1.0, 1.01], epsilon=0.02)


def test_coverage_bound_is_epsilon_plus_eta_plus_offset_norm():
    # 0.02 + 0.01 + ||(0.03, 0.04, 0)|| = 0.02 + 0.01 + 0.05 = 0.08
    assert coverage_bound(0.02, 0.01, [0.03, 0.04, 0.0]) == pytest.approx(0.08)
    # defaults: epsilon 0.01, eta 0, ||delta_o|| = z_g = 0.12 -> 0.13 <= r_o = 0.20;
    # ||delta_b|| = z_p = 0.18 -> 0.19 <= r_b = 0.20
    cfg = TransportConfig()
    assert coverage_bound(cfg.epsilon, 0.0, cfg.delta_o()) == pytest.approx(0.13)
    assert covers(cfg.epsilon, 0.0, cfg.delta_o(), r=0.20)
    assert not covers(cfg.epsilon, 0.0, cfg.delta_o(), r=0.12)
    assert coverage_bound(cfg.epsilon, 0.0, cfg.delta_b()) == pytest.approx(0.19)
    assert covers(0.02, 0.03, [0.0, 0.0, 0.15], r=0.20)  # boundary: 0.20 <= 0.20


@pytest.mark.parametrize(
    "field, value",
    [("S", 0.0), ("K_p", -1.0), ("epsilon", 0.0), ("N_app", 0), ("N_place", 2.5), ("n_act", 0),
     ("lift_margin", 0.0), ("rho_o", (0.0,)), ("z_p", math.nan)],
)
def test_config_rejects_bad_values_naming_the_field(field, value):
    with pytest.raises(ValueError, match=f"TransportConfig.{field}"):
        TransportConfig(**{field: value})


def test_bad_positions_are_rejected():
    with pytest.raises(ValueError, match="p_ee"):
        controller_action([0, 0, 0], [0, 0], 1.0, 0.05, gripper_open=True)
    with pytest.raises(ValueError, match="c_hat"):
        handoff_position([0, 0, np.nan], [0, 0, 0])
