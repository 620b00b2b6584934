"""Shared fixtures. Simulator tests are marked ``sim``; they share one LiberoSim per session."""

import os

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")


@pytest.fixture(scope="session")
def sim():
    from glovla.scenes import simulator
    from glovla.sim import SimConfig

    s = simulator(SimConfig(image_size=64))
    yield s
    s.close()
