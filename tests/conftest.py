"""Shared fixtures. Simulator tests are marked ``sim``; they share one LiberoSim per session."""

import os

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")


@pytest.fixture(scope="session")
def sim():
    from glovla.sim import LiberoSim, SimConfig

    s = LiberoSim(SimConfig(image_size=64))
    yield s
    s.close()
