"""LIBERO-Plus variants built in the simulator, one per exact axis: what each changes, and only that."""

import mujoco
import numpy as np
import pytest

from glovla import constants as K
from glovla.challenge import SceneBuildError
from glovla.liberoplus.camera import camera_pose
from glovla.liberoplus.variants import parse_variant

pytestmark = pytest.mark.sim

TASK = "alphabet_soup"
B = "pick_up_the_alphabet_soup_and_place_it_in_the_basket"


def _agentview(sim):
    raw = sim.raw_env.env.sim.model._model
    cam = mujoco.mj_name2id(raw, mujoco.mjtObj.mjOBJ_CAMERA, "agentview")
    return raw.cam_pos[cam].copy(), np.asarray(sim.raw_env.env.sim.data.cam_xpos[cam]).copy()


def test_camera_variant_moves_the_agentview_only(sim, plus_data):
    name = B + "_view_30_15_150_2_350_initstate_0"
    clean = sim.reset(TASK, 0, warmup=False)
    clean_px = sim.observe(pixels=True)
    obs = sim.reset(TASK, 0, scene=name, warmup=False)
    pos, xpos = _agentview(sim)
    want, _ = camera_pose(parse_variant(name).camera)
    np.testing.assert_allclose(pos, want, atol=1e-12)
    np.testing.assert_allclose(xpos, want, atol=1e-9)  # the world pose follows after the reset's forward
    px = sim.observe(pixels=True)
    assert np.abs(px[K.IMAGE].astype(int) - clean_px[K.IMAGE]).mean() > 5
    np.testing.assert_array_equal(px[K.WRIST_IMAGE], clean_px[K.WRIST_IMAGE])
    np.testing.assert_array_equal(obs[K.OBJECT_CENTER], clean[K.OBJECT_CENTER])


def test_robot_init_pose_is_present_after_reset_and_warm_up(sim, plus_data):
    name = B + "_view_0_0_100_0_0_initstate_250"
    pose = plus_data.arm_pose(250)
    sim.reset(TASK, 0, scene=name, warmup=False)
    np.testing.assert_allclose(sim.joint_pos(), pose, atol=1e-12)
    official = sim.init_states(TASK)[0]
    assert np.abs(official[1:8] - pose).max() > 0.05  # the official state's arm is elsewhere
    sim.reset(TASK, 0, scene=name)  # the warm-up holds the pose (the nullspace target is pose N too)
    np.testing.assert_allclose(sim.joint_pos(), pose, atol=1e-5)
    # the objects are where the official init state puts them
    sim.reset(TASK, 0, scene=name, warmup=False)
    state = sim.get_state()
    np.testing.assert_array_equal(state[8:1 + 9 + 7 * 7], official[8:1 + 9 + 7 * 7])


def test_language_variant_reaches_the_prompt(sim, plus_data):
    name = B + "_language_2_view_0_0_100_0_0_initstate_0"
    obs = sim.reset(TASK, 0, scene=name)
    text = plus_data.bddl("libero_object", B + "_language_2")
    assert obs[K.PROMPT] != "pick up the alphabet soup and place it in the basket"
    assert " ".join(obs[K.PROMPT].split()) in " ".join(text.split())
    assert sim.instruction == obs[K.PROMPT]
    clean = sim.reset(TASK, 0)
    assert clean[K.PROMPT] == "pick up the alphabet soup and place it in the basket"


def test_noise_changes_only_the_agentview_and_is_reproducible(sim, plus_data):
    name = B + "_view_0_0_100_0_0_initstate_0_noise_15"  # Gaussian blur, severity 5
    sim.reset(TASK, 0, warmup=False)
    clean = sim.observe(pixels=True)
    sim.reset(TASK, 0, scene=name, warmup=False)
    a = sim.observe(pixels=True)
    assert a[K.IMAGE].shape == clean[K.IMAGE].shape
    assert np.abs(a[K.IMAGE].astype(int) - clean[K.IMAGE]).mean() > 1
    # a blur lowers the high frequencies: neighbour differences drop
    def grad(img):
        return np.abs(np.diff(img.astype(int), axis=1)).mean()
    assert grad(a[K.IMAGE]) < 0.7 * grad(clean[K.IMAGE])
    np.testing.assert_array_equal(a[K.WRIST_IMAGE], clean[K.WRIST_IMAGE])
    sim.reset(TASK, 0, scene=name, warmup=False)
    np.testing.assert_array_equal(sim.observe(pixels=True)[K.IMAGE], a[K.IMAGE])  # same episode, same frames


def test_layout_level_variant_starts_from_its_own_state(sim, plus_data):
    name = B + "_level1_sample1"
    sim.reset(TASK, 0, scene=name, warmup=False)
    np.testing.assert_allclose(sim.get_state(), plus_data.layout_state("libero_object", name), atol=1e-12)
    assert len(sim.init_states(TASK)) == 50  # the clean task keeps its 50
    with pytest.raises(IndexError, match=r"\[0, 0\]"):
        sim.reset(TASK, 1, scene=name)
    assert not sim.success()


def test_approximate_axes_are_refused_by_name(sim, plus_data):
    for suffix, piece in (("_light_3", "light scene"), ("_table_2", "textures"), ("_add_1", "new objects")):
        with pytest.raises(SceneBuildError, match=f"{B}{suffix}.*{piece}"):
            sim.reset(TASK, 0, scene=B + suffix)
    with pytest.raises(SceneBuildError, match="belongs to task"):
        sim.reset("butter", 0, scene=B + "_light_3")
