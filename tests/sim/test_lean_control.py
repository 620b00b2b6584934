"""glovla.sim.lean_control's guard on literal stand-ins; the asset cache setting of SimConfig."""

from types import SimpleNamespace

import pytest

from glovla.sim.lean_control import LeanArmControl, unsupported


def _osc(**overrides):
    from robosuite.controllers.osc import OperationalSpaceController

    c = OperationalSpaceController.__new__(OperationalSpaceController)  # attributes only, no sim
    c.interpolator_pos = c.interpolator_ori = None
    c.impedance_mode = "fixed"
    for k, v in overrides.items():
        setattr(c, k, v)
    return c


def _env(controller, robots=1, gripper=None):
    from robosuite.models.grippers.panda_gripper import PandaGripper

    gripper = gripper or PandaGripper.__new__(PandaGripper)
    robot = SimpleNamespace(controller=controller, has_gripper=True, gripper=gripper)
    return SimpleNamespace(robots=[robot] * robots)


def test_the_libero_setting_is_supported():
    assert unsupported(_env(_osc())) is None


@pytest.mark.parametrize("env, words", [
    (lambda: _env(_osc(), robots=2), "one robot"),
    (lambda: _env(SimpleNamespace()), "not robosuite's OSC"),
    (lambda: _env(_osc(interpolator_pos=object())), "interpolates"),
    (lambda: _env(_osc(impedance_mode="variable")), "impedance"),
    (lambda: _env(_osc(), gripper=SimpleNamespace(format_action=lambda a: a)), "Panda gripper"),
])
def test_anything_else_keeps_robosuites_path_with_a_reason(env, words):
    inner = env()
    reason = unsupported(inner)
    assert reason is not None and words in reason
    with pytest.raises(ValueError, match=words):
        LeanArmControl.install(inner)


def test_the_asset_cache_setting_is_checked():
    from glovla.sim import SimConfig

    assert SimConfig().asset_cache_mb == 256  # glovla.constants.SIM_ASSET_CACHE_MB (MuJoCo's: 500)
    assert SimConfig(asset_cache_mb=None).asset_cache_mb is None  # leave MuJoCo's setting
    assert SimConfig(asset_cache_mb=0).asset_cache_mb == 0
    for bad in (-1, 1 << 21):
        with pytest.raises(ValueError, match="asset_cache_mb"):
            SimConfig(asset_cache_mb=bad)


@pytest.mark.sim
def test_a_build_sets_mujocos_asset_cache_capacity_and_an_empty_cache_stays_empty():
    import mujoco

    from glovla.scenes import simulator
    from glovla.sim import SimConfig

    cache = mujoco.mj_getCache()
    before = mujoco.mj_getCacheCapacity(cache)
    try:
        with simulator(SimConfig(image_size=64, asset_cache_mb=0)) as sim:
            sim.reset("butter", 0)
            assert mujoco.mj_getCacheCapacity(cache) == 0 and mujoco.mj_getCacheSize(cache) == 0
    finally:  # the cache is process-wide: leave it as the other tests found it
        mujoco.mj_setCacheCapacity(cache, before)
