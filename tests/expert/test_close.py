"""The expert's close phase ends once the fingers have settled (observable), not after a fixed wait.

A stand-in simulator with literal boxes: the expert is put in its ``close`` phase and fed finger
positions that close and then stop; the guard must hand over to ``lift`` on the first still step
(after ``close_min_steps``), wait the full ``close_steps`` while the fingers keep moving, and wait the
full ``close_steps`` with ``close_settle_m = 0`` (the demos made before the change).
"""

import numpy as np
import pytest

from glovla import constants as K
from glovla.expert.scripted import ExpertConfig, ScriptedExpert


class _Table:
    """A 0.04 m cube at the origin and the basket at +x; fingers along y."""

    def object_bounds(self):
        return np.array([-0.02, -0.02, 0.0]), np.array([0.02, 0.02, 0.04])

    def basket_bounds(self):
        return np.array([0.18, -0.08, 0.0]), np.array([0.34, 0.08, 0.07])

    def fingertips(self):
        return np.array([0.0, -0.042, 0.02]), np.array([0.0, 0.042, 0.02])

    def object_corners(self):
        return np.array([[x, y, z] for x in (-0.02, 0.02) for y in (-0.02, 0.02) for z in (0.0, 0.04)])

    def other_object_bounds(self):
        return {}


def _obs(finger):
    return {K.EEF_POS: np.array([0.0, 0.0, 0.02]), K.EEF_QUAT: np.array([1.0, 0.0, 0.0, 0.0]),
            K.OBJECT_CENTER: np.array([0.0, 0.0, 0.02]), K.BASKET_CENTER: np.array([0.26, 0.0, 0.035]),
            K.GRIPPER_QPOS: np.array([finger, -finger])}


def _close_length(config, fingers):
    """Steps the expert spends in ``close`` when it sees ``fingers`` (m, one per query)."""
    ex = ScriptedExpert(_Table(), seed=0, config=config, start_phase="close")
    ex._grasp_offset = 0.02  # as the descend guard sets it
    for f in fingers:
        ex.infer(_obs(f))
        if ex.phase != "close":
            break
    return ex.phase_log.count("close"), ex.phase


CLOSING = [0.0398, 0.0393, 0.0372, 0.0338, 0.0297, 0.0252, 0.0213]  # measured on cream cheese
STILL = [0.0213] * 20


def test_the_lift_starts_on_the_first_still_step():
    n, phase = _close_length(ExpertConfig(), CLOSING + STILL)
    assert phase == "lift"
    assert n == len(CLOSING)  # the step that sees no finger motion already lifts


def test_a_still_gripper_waits_at_least_close_min_steps():
    n, phase = _close_length(ExpertConfig(close_min_steps=3), STILL)
    assert (n, phase) == (3, "lift")


def test_moving_fingers_wait_the_full_close_steps():
    moving = list(np.linspace(0.04, 0.01, 30))  # 1 mm per step, never settled
    n, phase = _close_length(ExpertConfig(), moving)
    assert (n, phase) == (ExpertConfig().close_steps, "lift")


@pytest.mark.parametrize("close_steps", [12, 5])
def test_settle_off_reproduces_the_fixed_wait(close_steps):
    n, phase = _close_length(ExpertConfig(close_settle_m=0.0, close_steps=close_steps), CLOSING + STILL)
    assert (n, phase) == (close_steps, "lift")
