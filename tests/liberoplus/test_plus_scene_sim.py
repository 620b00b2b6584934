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


def test_light_variant_changes_both_cameras_and_the_model_lights(sim, plus_data):
    from glovla.liberoplus.approx import sample_light

    sim.reset(TASK, 0, warmup=False)
    clean = sim.observe(pixels=True)
    base = sim.raw_env.env.sim.model._model.light_diffuse.copy()
    name = B + "_light_3"
    sim.reset(TASK, 0, scene=name, warmup=False)
    px = sim.observe(pixels=True)
    raw = sim.raw_env.env.sim.model._model
    light = sample_light(name)
    np.testing.assert_allclose(raw.light_diffuse, base * light["scale"] * light["color"])
    for cam in (K.IMAGE, K.WRIST_IMAGE):
        assert np.abs(px[cam].astype(int) - clean[cam]).mean() > 3
    assert not sim.scene.variant.exact


def test_background_variant_retextures_the_floor_from_libero_files(sim, plus_data):
    from glovla.liberoplus.approx import FLOOR_TEXTURE_NAME, pick_background, texture_pixels
    from glovla.sim.libero_setup import libero_path

    name = B + "_table_2"
    sim.reset(TASK, 0, scene=name, warmup=False)
    sim.renderer.restore_texture_pixels()  # the model's copy was given back: read what GL draws
    raw = sim.raw_env.env.sim.model._model
    tid = mujoco.mj_name2id(raw, mujoco.mjtObj.mjOBJ_TEXTURE, FLOOR_TEXTURE_NAME)
    w, h, adr = int(raw.tex_width[tid]), int(raw.tex_height[tid]), int(raw.tex_adr[tid])
    file = pick_background(name, "table")[FLOOR_TEXTURE_NAME]
    want = texture_pixels(f"{libero_path('assets')}/textures/{file}", w, h)
    np.testing.assert_array_equal(raw.tex_data[adr:adr + w * h * 3], want.reshape(-1))
    px = sim.observe(pixels=True)
    sim.reset(TASK, 0, warmup=False)  # a fresh build: the clean floor again
    sim.renderer.restore_texture_pixels()
    raw = sim.raw_env.env.sim.model._model
    assert not np.array_equal(raw.tex_data[adr:adr + w * h * 3], want.reshape(-1))
    assert np.abs(px[K.IMAGE].astype(int) - sim.observe(pixels=True)[K.IMAGE]).mean() > 3


def test_layout_add_variant_stands_substitutes_where_the_new_objects_stood(sim, plus_data):
    name = B + "_add_3"
    shipped = plus_data.layout_state("libero_object", name)
    sim.reset(TASK, 0, scene=name, warmup=False)
    scene = sim.scene
    assert scene.added and all(new.rsplit("_", 1)[0] in
                               ("cream_cheese", "bbq_sauce", "ketchup", "chocolate_pudding", "orange_juice",
                                "tomato_sauce", "butter", "milk", "salad_dressing")
                               for new in scene.added.values())
    state = sim.get_state()
    for qa, _z0, _q0 in scene._added_pose.values():
        np.testing.assert_allclose(state[1 + qa:1 + qa + 2], shipped[1 + qa:1 + qa + 2])  # same x, y
    np.testing.assert_allclose(state[1:1 + 9], shipped[1:1 + 9])  # the arm and gripper as shipped
    goal = sim.raw_env.env.parsed_problem["goal_state"]
    assert goal == [["in", "alphabet_soup_1", "basket_1_contain_region"]] and not sim.success()


def test_a_variant_of_another_task_is_refused(sim, plus_data):
    with pytest.raises(SceneBuildError, match="belongs to task"):
        sim.reset("butter", 0, scene=B + "_light_3")


def test_five_added_objects_with_a_repeated_substitute_all_stand_in_the_scene(sim, plus_data):
    name = B + "_add_25"  # five new objects, four grocery items free: bbq sauce stands in twice
    sim.reset(TASK, 0, scene=name, warmup=False)
    subs = sorted(sim.scene.added.values())
    assert len(subs) == 5 and {"bbq_sauce_1", "bbq_sauce_2"} <= set(subs)
    bodies = sim.raw_env.env.obj_body_id
    assert all(s in bodies for s in subs)
    state = sim.get_state()
    assert state.shape == plus_data.layout_state("libero_object", name).shape
