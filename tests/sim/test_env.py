"""Simulator tests: reset determinism, observations, pixels on demand, bad inputs."""

import numpy as np
import pytest

from glovla import constants as K
from glovla.sim import InvalidActionError

pytestmark = pytest.mark.sim


def _rollout(sim, init_index, n=25):
    sim.reset("alphabet_soup", init_index)
    rng = np.random.default_rng(7)
    for _ in range(n):
        sim.step(np.r_[rng.uniform(-1, 1, 6), rng.choice([-1.0, 1.0])])
    return sim.get_state()


def test_reset_to_the_same_init_state_is_deterministic(sim):
    a = _rollout(sim, 3)
    _rollout(sim, 4)  # something else in between
    b = _rollout(sim, 3)
    np.testing.assert_array_equal(a, b)


def test_reset_loads_the_official_init_state(sim):
    sim.reset("alphabet_soup", 2, warmup=False)
    official = sim.init_states("alphabet_soup")[2]
    np.testing.assert_allclose(sim.get_state()[1:], official[1:], atol=1e-9)
    before = sim.observe()[K.EEF_POS]
    obs = sim.reset("alphabet_soup", 2)  # with warm-up the objects settle, the arm stays put
    assert sim.t == 0
    assert 0.0 < np.linalg.norm(obs[K.EEF_POS] - before) < 0.01
    assert np.abs(sim.get_state()[1:] - official[1:]).max() > 1e-6  # the warm-up steps did run


def test_observation_keys_shapes_and_ranges(sim):
    obs = sim.reset("cream_cheese", 0)
    assert K.IMAGE not in obs and K.WRIST_IMAGE not in obs
    assert obs[K.STATE].shape == (8,)
    np.testing.assert_array_equal(obs[K.STATE][:3], obs[K.EEF_POS])
    np.testing.assert_array_equal(obs[K.STATE][6:], obs[K.GRIPPER_QPOS])
    assert obs[K.PROMPT] == "pick up the cream cheese and place it in the basket"
    # The gripper starts open (each finger ~4 cm) above the floor, objects rest on the floor.
    assert np.all(np.abs(obs[K.GRIPPER_QPOS]) > 0.03)
    assert 0.15 < obs[K.EEF_POS][2] < 0.35
    lo, hi = sim.object_bounds()
    assert np.all(lo <= obs[K.OBJECT_CENTER]) and np.all(obs[K.OBJECT_CENTER] <= hi)
    assert abs(lo[2]) < 0.01  # resting on the floor (z = 0)
    blo, bhi = sim.basket_bounds()
    assert 0.1 < bhi[2] - blo[2] < 0.2 and obs[K.BASKET_CENTER][1] > 0.1


def test_pixels_are_rendered_only_when_asked(sim):
    sim.reset("alphabet_soup", 0)
    before = sim.renders
    for _ in range(5):
        sim.step([0, 0, 0, 0, 0, 0, -1])
        sim.observe()
    assert sim.renders == before
    obs = sim.observe(pixels=True)
    assert sim.renders == before + 2
    for key in K.PIXEL_KEYS:
        img = obs[key]
        assert img.shape == (64, 64, 3) and img.dtype == np.uint8
        assert 20 < img.mean() < 235 and img.std() > 5  # a real scene, not a blank frame


def test_bad_inputs_are_clear_errors_and_never_reach_mujoco(sim):
    with pytest.raises(KeyError, match="valid tasks"):
        sim.reset("mustard", 0)
    with pytest.raises(IndexError, match=r"\[0, 49\]"):
        sim.reset("alphabet_soup", 50)
    with pytest.raises(IndexError):
        sim.reset("alphabet_soup", -1)
    sim.reset("alphabet_soup", 0)
    state = sim.get_state()
    for bad in ([np.nan] * 7, [0.0] * 6, [2.0] + [0.0] * 6):
        with pytest.raises(InvalidActionError):
            sim.step(bad)
    np.testing.assert_array_equal(sim.get_state(), state)
    assert sim.t == 0


def test_robosuite_observables_off_leave_the_dynamics_and_frames_unchanged(sim):
    """They are off by default (LiberoSim never reads them); on or off, every state is the same."""
    from glovla.scenes import simulator
    from glovla.sim import SimConfig

    assert not sim.config.robosuite_observables
    sim.reset("butter", 3)
    assert not any(o.is_enabled() for o in sim.raw_env.env._observables.values())
    with simulator(SimConfig(image_size=64, robosuite_observables=True)) as on:
        on.reset("butter", 3)
        assert all(o.is_enabled() for o in on.raw_env.env._observables.values())
        rng = np.random.default_rng(11)
        for i in range(40):
            a = np.r_[0.8 * rng.uniform(-1, 1, 6), [1.0 if i > 20 else -1.0]]
            on.step(a)
            sim.step(a)
            np.testing.assert_array_equal(on.get_state(), sim.get_state(), err_msg=f"step {i}")
        a, b = on.observe(pixels=True), sim.observe(pixels=True)
        for key in (K.IMAGE, K.WRIST_IMAGE, K.STATE, K.OBJECT_CENTER):
            np.testing.assert_array_equal(a[key], b[key])


def test_skipping_the_controllers_duplicate_forward_leaves_every_state_bit_identical(sim):
    """robosuite's OSC controller recomputes mj_forward on the state the environment has just
    forwarded; skipping it (the default) changes no state, across a reset too, and saves one
    mj_forward per physics substep (with the split substeps of lean control, all but one)."""
    import mujoco

    from glovla.scenes import simulator
    from glovla.sim import SimConfig

    assert not sim.config.duplicate_forward
    calls = {"n": 0}
    real = mujoco.mj_forward

    def counting(m, d):
        calls["n"] += 1
        return real(m, d)

    with simulator(SimConfig(image_size=64, duplicate_forward=True)) as twice:
        for init in (3, 4):  # a second reset: the controller is given the proxy again
            twice.reset("butter", init)
            sim.reset("butter", init)
            rng = np.random.default_rng(init)
            counts = {}
            for i in range(30):
                a = np.r_[0.8 * rng.uniform(-1, 1, 6), [1.0 if i > 15 else -1.0]]
                for name, s in (("twice", twice), ("once", sim)):
                    calls["n"] = 0
                    mujoco.mj_forward = counting
                    try:
                        s.step(a)
                    finally:
                        mujoco.mj_forward = real
                    counts[name] = calls["n"]
                np.testing.assert_array_equal(twice.get_state(), sim.get_state(), err_msg=f"init {init} step {i}")
            substeps = 25  # 500 Hz physics, 20 Hz control
            # robosuite: the environment's and the controller's on every substep; the default: the
            # policy substep's own only (the controller's skipped; the other 24 substeps start
            # with mj_step1, glovla.sim.lean_control)
            assert counts == {"twice": 2 * substeps, "once": 1}, counts


def test_lean_substep_control_leaves_every_state_and_control_bit_identical(sim):
    """glovla.sim.lean_control does the OSC arithmetic of the 24 non-policy substeps without
    robosuite's bookkeeping, as MuJoCo's split step (mj_step1 / control / mj_step2): every state
    and actuator control equals robosuite's own path, over gripper closes and opens and a second
    reset (a new controller), and both really run."""
    import mujoco

    from glovla.scenes import simulator
    from glovla.sim import SimConfig
    from glovla.sim.lean_control import LeanArmControl

    calls = {"n": 0, "step1": 0}
    real, real_step1 = LeanArmControl.substep, mujoco.mj_step1

    def counting(self, action):
        calls["n"] += 1
        return real(self, action)

    def counting_step1(m, d):
        calls["step1"] += 1
        return real_step1(m, d)

    with simulator(SimConfig(image_size=64, lean_control=False)) as plain:
        for init in (1, 2):
            plain.reset("butter", init)
            sim.reset("butter", init)
            assert sim.config.lean_control and sim.lean_control_off is None
            assert plain.lean_control_off == "off in SimConfig"
            np.testing.assert_array_equal(plain.get_state(), sim.get_state())
            rng = np.random.default_rng(10 + init)
            for i in range(40):
                a = np.r_[0.8 * rng.uniform(-1, 1, 6), [1.0 if (i // 10) % 2 else -1.0]]
                plain.step(a)
                calls["n"] = calls["step1"] = 0
                LeanArmControl.substep, mujoco.mj_step1 = counting, counting_step1
                try:
                    sim.step(a)
                finally:
                    LeanArmControl.substep, mujoco.mj_step1 = real, real_step1
                # 25 substeps, the first robosuite's policy step
                assert calls == {"n": 24, "step1": 24}, calls
                np.testing.assert_array_equal(plain.get_state(), sim.get_state(), err_msg=f"init {init} step {i}")
                np.testing.assert_array_equal(plain.raw_env.env.sim.data.ctrl, sim.raw_env.env.sim.data.ctrl)
            gp, gs = plain.raw_env.env.robots[0].gripper, sim.raw_env.env.robots[0].gripper
            np.testing.assert_array_equal(gp.current_action, gs.current_action)
