"""The Gymnasium environment: Gymnasium's own checker, spaces, seeding, truncation, success."""

from __future__ import annotations

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")
pytestmark = pytest.mark.sim


def test_gymnasiums_checker_passes_with_and_without_pixels():
    import warnings

    from gymnasium.utils.env_checker import check_env

    import glovla.envs  # noqa: F401  (registers the id)

    for pixels in (False, True):
        env = gym.make("glovla/LiberoObject-v0", task="ketchup", image_size=32, pixels=pixels)
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("error", UserWarning)  # the checker's complaints fail the test
                check_env(env.unwrapped, skip_render_check=False)
        finally:
            env.close()


def test_spaces_seeding_truncation_and_a_challenge_scene():
    env = gym.make("glovla.envs:glovla/LiberoObject-v0", task="milk", scene="clutter-1", image_size=32,
                   max_steps=3)
    try:
        obs, info = env.reset(seed=7)
        assert env.observation_space.contains(obs) and set(obs) == {
            "state", "object_center", "basket_center", "image", "wrist_image"}
        assert obs["image"].shape == (32, 32, 3) and info["scene"] == "clutter-1" and info["task"] == "milk"
        first = info["init_index"]
        assert env.reset(seed=7)[1]["init_index"] == first  # the seed picks the init state
        assert env.reset(options={"init_index": 5})[1]["init_index"] == 5
        for t in range(3):
            obs, reward, terminated, truncated, info = env.step(np.zeros(7, np.float32))
            assert (reward, terminated, truncated) == (0.0, False, t == 2)
        assert env.render().shape == (32, 32, 3)
        with pytest.raises(ValueError, match=r"in \[-1, 1\]"):
            env.step(np.full(7, 2.0, np.float32))
    finally:
        env.close()
    with pytest.raises(KeyError, match="unknown scene"):
        gym.make("glovla.envs:glovla/LiberoObject-v0", scene="nowhere-9")


def test_the_expert_succeeds_through_the_env_and_is_rewarded_once():
    """Actions from the privileged expert (reading the simulator behind the env) reach LIBERO's
    success predicate: reward 1.0 and terminated on that step, reward 0.0 after."""
    from glovla.expert.scripted import ScriptedExpert

    env = gym.make("glovla.envs:glovla/LiberoObject-v0", task="ketchup", init_index=0, pixels=False)
    try:
        env.reset(seed=0)
        sim = env.unwrapped._sim
        expert = ScriptedExpert(sim, seed=0)
        rewards, terminated = [], False
        while not terminated and len(rewards) < 280:
            _, r, terminated, truncated, info = env.step(expert.infer(sim.observe())["actions"][0])
            rewards.append(r)
        assert terminated and info["success"] and rewards[-1] == 1.0 and sum(rewards) == 1.0
        assert env.step(np.zeros(7, np.float32))[1] == 0.0  # success again: no second reward
    finally:
        env.close()
