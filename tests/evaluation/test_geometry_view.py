"""The observation view that adds the scene's boxes when first read (no simulator is built)."""

from types import SimpleNamespace

import numpy as np
import pytest

from glovla import constants as K
from glovla.evaluation import episode
from glovla.evaluation.episode import GEOMETRY_KEYS, with_geometry


@pytest.fixture
def counted(monkeypatch):
    calls = []

    def fake_geometry(sim, target, basket):
        calls.append((sim.t, target, basket))
        return {K.OBSTACLES: np.zeros((2, 2, 3)), K.OBJECT_BOUNDS: np.ones((2, 3)),
                K.BASKET_BOUNDS: np.full((2, 3), 2.0)}

    monkeypatch.setattr(episode, "geometry", fake_geometry)
    return calls


def test_the_boxes_are_computed_once_and_only_when_read(counted):
    sim = SimpleNamespace(t=5)
    obs = with_geometry({K.STATE: np.arange(3.0), K.OBJECT_CENTER: np.zeros(3)}, sim, "milk_1", "basket_1")
    assert K.OBSTACLES in obs and K.STATE in obs and "nothing" not in obs
    np.testing.assert_array_equal(obs[K.STATE], np.arange(3.0))
    assert counted == []  # no box read yet: nothing computed
    assert obs[K.OBJECT_BOUNDS][0, 0] == 1.0 and obs[K.BASKET_BOUNDS][1, 2] == 2.0
    assert obs[K.OBSTACLES].shape == (2, 2, 3)
    assert counted == [(5, "milk_1", "basket_1")]  # once, for the observation's step
    assert list(obs) == [K.STATE, K.OBJECT_CENTER, *GEOMETRY_KEYS] and len(obs) == 5
    copy = dict(obs)  # what a policy query makes of it
    assert set(copy) == set(obs) and copy[K.OBSTACLES] is obs[K.OBSTACLES]


def test_boxes_read_after_the_simulator_stepped_are_refused(counted):
    sim = SimpleNamespace(t=7)
    obs = with_geometry({K.STATE: np.zeros(3)}, sim, "milk_1", "basket_1")
    sim.t = 8
    np.testing.assert_array_equal(obs[K.STATE], np.zeros(3))  # the observation itself still reads
    with pytest.raises(RuntimeError, match="after the simulator stepped"):
        obs[K.OBSTACLES]
    assert counted == []
