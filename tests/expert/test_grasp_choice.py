"""The expert's grasp choice (yaw and shift) on literal boxes, through a stand-in simulator."""

import numpy as np
import pytest

from glovla import constants as K
from glovla.expert.scripted import ExpertConfig, ScriptedExpert


class _Boxes:
    """The three privileged reads ``_choose_yaw`` makes: fingers along world y, a 0.080 x 0.043 m
    box (cream cheese) at the origin, one tall neighbour at +x."""

    def __init__(self, neighbour_lo, neighbour_hi):
        self.others = {"can": (np.asarray(neighbour_lo, float), np.asarray(neighbour_hi, float))}

    def fingertips(self):
        return np.array([0.0, -0.042, 0.05]), np.array([0.0, 0.042, 0.05])

    def object_corners(self):
        return np.array([[x, y, z] for x in (-0.04, 0.04) for y in (-0.0215, 0.0215) for z in (0.0, 0.018)])

    def other_object_bounds(self):
        return self.others


def _choose(config, sim):
    ex = ScriptedExpert(sim, seed=0, config=config)
    yaw = ex._choose_yaw({K.OBJECT_CENTER: np.zeros(3)})
    return np.rad2deg(yaw), ex.grasp_shift


# fingertip clearance 0.024 m at no yaw and no shift: below min_clearance_m = 0.03
NEAR = ([0.015, -0.10, 0.0], [0.08, -0.074, 0.076])


def test_a_close_neighbour_shifts_the_grasp_along_the_box_instead_of_turning_it():
    yaw, shift = _choose(ExpertConfig(), _Boxes(*NEAR))
    assert yaw == 0.0
    assert shift[0] < -0.005 and abs(shift[1]) < 1e-9  # along the box, away from the neighbour


def test_without_the_fit_margin_the_box_is_turned_to_a_tight_fit():
    yaw, _ = _choose(ExpertConfig(min_fit_margin_m=0.0), _Boxes(*NEAR))
    assert yaw == pytest.approx(-22.5)
    # turned, the box is 0.043 cos 22.5 + 0.080 sin 22.5 = 0.070 m across the fingers (limit 0.072)


def test_a_far_neighbour_changes_nothing():
    for cfg in (ExpertConfig(), ExpertConfig(min_fit_margin_m=0.0)):
        yaw, shift = _choose(cfg, _Boxes([0.3, 0.3, 0.0], [0.4, 0.4, 0.1]))
        assert yaw == 0.0 and not shift.any()
