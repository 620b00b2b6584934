"""The randomized-look training scene (glovla.randomization): its ranges, that it changes pixels
and never physics, and that demo generation records it."""

import h5py
import numpy as np
import pytest

from glovla import constants as K
from glovla.errors import InvalidValueError
from glovla.randomization import RandomizationConfig, RandomizedScene, config_from_overrides, procedural_texture


def test_config_validates_and_reads_overrides():
    assert config_from_overrides({"light": [0.3, 2.0], "p_floor": 1}).light == (0.3, 2.0)
    with pytest.raises(InvalidValueError, match="unknown randomization field"):
        config_from_overrides({"floor_texture": 1})
    with pytest.raises(InvalidValueError, match="probability"):
        RandomizationConfig(p_walls=1.5)
    with pytest.raises(InvalidValueError, match="low <= high"):
        RandomizationConfig(light=(2.0, 1.0))
    a, b = RandomizedScene(RandomizationConfig()), RandomizedScene(RandomizationConfig(seed=1))
    assert a.id != b.id and a.id == RandomizedScene().id


def test_procedural_textures_fill_the_size_and_differ():
    rng = np.random.default_rng(0)
    texs = [procedural_texture(255, 300, rng) for _ in range(6)]
    assert all(t.shape == (255, 300, 3) and t.dtype == np.uint8 for t in texs)
    assert all(t.std() > 5 for t in texs)  # patterned, not flat
    assert len({t.tobytes() for t in texs}) == 6


@pytest.mark.sim
def test_a_randomized_scene_changes_pixels_not_physics(sim):
    actions = [np.array([0.3, -0.2, -0.4, 0, 0, 0, -1.0])] * 15 + [np.array([0, 0, 0.5, 0, 0, 0, 1.0])] * 10

    def roll(scene):
        obs = sim.reset("milk", 3, scene=scene)
        first = sim.observe(pixels=True)
        states = [sim.get_state()]
        for a in actions:
            sim.step(a)
            states.append(sim.get_state())
        return np.asarray(states), first, obs

    clean, px_clean, obs_clean = roll(None)
    scene = RandomizedScene(RandomizationConfig(p_floor=1.0, p_walls=1.0))
    rand, px_rand, obs_rand = roll(scene)
    np.testing.assert_array_equal(rand, clean)  # the same physics, step for step
    np.testing.assert_array_equal(obs_rand[K.OBJECT_CENTER], obs_clean[K.OBJECT_CENTER])
    for key in (K.IMAGE, K.WRIST_IMAGE):
        diff = np.abs(px_rand[key].astype(int) - px_clean[key].astype(int)).mean()
        assert diff > 10, key  # both cameras see the new floor and walls
    look = sim._scene.last_look
    assert look["textures"] == {"floor": True, "walls": True}
    # the same init state gives the same look; another gives another
    again, px_again, _ = roll(scene)
    np.testing.assert_array_equal(px_again[K.IMAGE], px_rand[K.IMAGE])
    sim.reset("milk", 4, scene=scene)
    assert not np.array_equal(sim.observe(pixels=True)[K.IMAGE], px_rand[K.IMAGE])
    # p = 0 and no other change: the standard scene's pixels back (textures restored)
    plain = RandomizedScene(RandomizationConfig(p_floor=0, p_walls=0, tint=0, light=(1, 1), light_tint=0,
                                                light_turn_deg=0, camera_shift_m=0, camera_turn_deg=0))
    _, px_plain, _ = roll(plain)
    np.testing.assert_array_equal(px_plain[K.IMAGE], px_clean[K.IMAGE])


@pytest.mark.sim
def test_demos_generate_records_the_randomization(tmp_path):
    from glovla.expert.rollout import generate_demos

    std, _ = generate_demos("butter", 1, tmp_path / "std", image_size=32, progress=False)
    rnd, _ = generate_demos("butter", 1, tmp_path / "rnd", image_size=32, progress=False,
                            randomize={"p_floor": 1.0})
    with h5py.File(std, "r") as a, h5py.File(rnd, "r") as b:
        assert "randomization" not in a["data"].attrs
        assert '"p_floor": 1.0' in b["data"].attrs["randomization"]
        np.testing.assert_array_equal(a["data/demo_0/states"][()], b["data/demo_0/states"][()])
        np.testing.assert_array_equal(a["data/demo_0/actions"][()], b["data/demo_0/actions"][()])
        assert not np.array_equal(a["data/demo_0/obs/agentview_rgb"][()], b["data/demo_0/obs/agentview_rgb"][()])


@pytest.mark.sim
def test_a_validation_look_retextures_only_the_arena(sim):
    sim.reset("milk", 3, scene="look-2")
    px = sim.observe(pixels=True)[K.IMAGE].astype(int)
    arena = sim.background_mask("agentview")
    assert sim._scene.id == "look-2"
    sim.reset("milk", 3)
    clean = sim.observe(pixels=True)[K.IMAGE].astype(int)
    diff = np.abs(px - clean).mean(axis=2)
    assert diff[arena].mean() > 10  # floor and walls are new
    assert diff[~arena].mean() < 0.5 * diff[arena].mean()  # robot and objects keep their look (reflected light aside)
    sim.reset("milk", 3, scene="look-3")
    assert np.abs(sim.observe(pixels=True)[K.IMAGE].astype(int) - px).mean() > 5  # another look


@pytest.mark.sim
def test_eval_on_a_validation_look_records_its_suite_and_scene(tmp_path):
    from glovla.cli import main
    from glovla.evaluation.protocol import RecordStore

    assert main(["eval", "--suite", "validation_looks", "--scenes", "look-1", "--tasks", "milk", "--method",
                 "glovla", "--policy", "oracle", "--runs", "1", "--episodes", "1", "--out", str(tmp_path),
                 "--json"]) == 0
    (r,) = RecordStore(tmp_path).load()
    assert (r["suite"], r["scene"], r["task"], r["init_index"], r["error"]) == \
        ("validation_looks", "look-1", "milk", 0, None)
    assert r["success"]  # the look changes no physics: the privileged local policies still succeed
