"""Step budgets from the demos' durations (glovla.control.budgets), on literal arrays."""

import math

import numpy as np
import pytest

from glovla.control.budgets import BUDGET_FACTOR, budget_of, budgets_from_durations, grasp_duration, place_duration


def test_grasp_duration_runs_from_the_clip_start_to_the_lift_guard():
    z = np.array([0.10, 0.10, 0.10, 0.11, 0.13, 0.149, 0.16, 0.20])
    assert grasp_duration(z, 1, 0.05) == 5  # first z >= 0.15 at t = 6, 5 steps after t_g0 = 1
    assert grasp_duration(z, 6, 0.05) == 0
    assert grasp_duration(z, 1, 0.2) is None  # never lifted that far
    assert grasp_duration(z, math.inf, 0.05) is None and grasp_duration(z, None, 0.05) is None
    with pytest.raises(ValueError, match="non-empty"):
        grasp_duration(np.zeros((3, 3)), 0, 0.05)


def test_place_duration_runs_to_the_demos_end():
    assert place_duration(166, 81) == 85
    assert place_duration(100, math.inf) is None
    with pytest.raises(ValueError, match="outside"):
        place_duration(50, 60)


def test_budget_is_twice_the_slowest_demo_rounded_up():
    assert BUDGET_FACTOR == 2.0
    assert budget_of([29, 49, 85, None]) == 170
    assert budget_of([31]) == 62
    assert budget_of([]) is None and budget_of([None]) is None
    assert budgets_from_durations([30, 36], [29, 85]) == {"N_grasp": 72, "N_place": 170}
    assert budget_of([10], factor=1.0) == 10
    with pytest.raises(ValueError, match=">= 1"):
        budget_of([10], factor=0.5)
