"""Challenge scenes in the simulator: official task-object poses, collision-free additions,
determinism across builds, unchanged success predicate, and visible appearance changes."""

import numpy as np
import pytest

from glovla import constants as K
from glovla.challenge import get_scene
from glovla.scenes import simulator
from glovla.sim import SimConfig

pytestmark = pytest.mark.sim

TASK = "ketchup"


@pytest.fixture(scope="module")
def scene_sim():
    s = simulator(SimConfig(image_size=64))
    yield s
    s.close()


def test_task_objects_start_at_the_official_init_state(scene_sim, sim):
    official = sim.init_states(TASK)[5]
    scene_sim.reset(TASK, 5, scene="medium-06", warmup=False)  # clutter + distraction + obstruction
    full = scene_sim.get_state()
    sc = scene_sim.scene
    nq0 = sc._clean_nq
    assert full.shape[0] == official.shape[0] + 13 * len(sc.added)
    np.testing.assert_array_equal(full[1:1 + nq0], official[1:1 + nq0])  # robot + task objects as official
    # the success predicate is LIBERO's own for the clean task (same goal)
    goal = scene_sim.raw_env.env.parsed_problem["goal_state"]
    sim.reset(TASK, 5)
    assert goal == sim.raw_env.env.parsed_problem["goal_state"]
    assert not scene_sim.success()


def _touching_pairs(sim) -> set[tuple[str, str]]:
    """Pairs of objects (LIBERO names) whose collision geoms are in contact now."""
    inner = sim.raw_env.env
    m, d = inner.sim.model, inner.sim.data
    roots = {b: n for n, b in inner.obj_body_id.items()}
    parent = m.body_parentid

    def owner(geom):
        b = int(m.geom_bodyid[geom])
        while b and b not in roots:
            b = int(parent[b])
        return roots.get(b)

    pairs = set()
    for i in range(d.ncon):
        c = d.contact[i]
        a, b = owner(c.geom1), owner(c.geom2)
        if a and b and a != b:
            pairs.add(tuple(sorted((a, b))))
    return pairs


def test_added_objects_are_clear_of_target_basket_and_each_other(scene_sim):
    for init in (0, 7, 19):
        scene_sim.reset(TASK, init, scene="hard-03")
        tgt_lo, tgt_hi = scene_sim.object_bounds()
        bas_lo, bas_hi = scene_sim.basket_bounds()
        boxes = scene_sim.other_object_bounds()
        added = [o.name for o in scene_sim.scene.added]
        assert len(added) == 1 + 2 + 6
        for name in added:
            lo, hi = boxes[name]
            assert lo[2] > -0.01 and lo[2] < 0.02, f"{name} is not standing on the floor after warm-up"
            for olo, ohi in ((tgt_lo, tgt_hi), (bas_lo, bas_hi)):  # no xy overlap with target or basket
                overlap = np.minimum(hi[:2], ohi[:2]) - np.maximum(lo[:2], olo[:2])
                assert np.any(overlap <= 0), f"{name} overlaps the target or basket at init {init}"
        touching = {p for p in _touching_pairs(scene_sim) if set(p) & set(added)}
        assert not touching, f"added objects touch at init {init}: {sorted(touching)}"
    # control: the check does see a contact when two added objects are pushed into each other
    inner = scene_sim.raw_env.env
    sc = scene_sim.scene
    a, b = sc._bound[1], sc._bound[2]
    qpos = inner.sim.data.qpos
    qpos[a.qpos_adr:a.qpos_adr + 2] = qpos[b.qpos_adr:b.qpos_adr + 2]
    inner.sim.forward()
    assert tuple(sorted((a.obj.name, b.obj.name))) in _touching_pairs(scene_sim)


def test_a_thin_book_beside_a_flat_target_stands_and_nothing_is_placed_into_it(scene_sim):
    """hard-08 x chocolate pudding: the book obstacle's footprint once came from its box's four
    corners only, look-alikes were placed into its faces and it was thrown out of the scene (init 0)
    or knocked over (inits 1 and 5)."""
    from glovla.sim.bodies import penetrations

    for init in (0, 1, 5):
        scene_sim.reset("chocolate_pudding", init, scene="hard-08")
        boxes = scene_sim.other_object_bounds()
        book = next(b for b in scene_sim.scene._bound if b.obj.category == "black_book")
        lo, hi = boxes[book.obj.name]
        assert hi[2] - lo[2] == pytest.approx(book.height, abs=0.005), f"the book fell over at init {init}"
        assert -0.45 < lo[0] < 0.45 and -0.5 < lo[1] < 0.5, f"the book left the workspace at init {init}"
        touching = {p for p in _touching_pairs(scene_sim) if book.obj.name in p}
        assert not touching, f"the book touches {sorted(touching)} at init {init}"
    # control: the guard reports an added object pushed into the target
    inner = scene_sim.raw_env.env
    raw, data = inner.sim.model._model, inner.sim.data
    geoms_of = {o.name: scene_sim.body_boxes()[o.name].geoms for o in scene_sim.scene.added}
    assert penetrations(raw, data, geoms_of) == []
    tlo, thi = scene_sim.object_bounds()
    qpos = inner.sim.data.qpos
    qpos[book.qpos_adr:book.qpos_adr + 2] = (tlo[:2] + thi[:2]) / 2
    inner.sim.forward()
    hits = penetrations(raw, data, geoms_of)
    assert any(a == book.obj.name and b.startswith("chocolate_pudding") for a, b, _ in hits), hits


def test_same_scene_and_init_give_identical_states_across_builds():
    states = []
    for _ in range(2):
        with simulator(SimConfig(image_size=64)) as s:
            s.reset(TASK, 3, scene="clutter-2")
            for _ in range(5):
                s.step([0.2, 0, -0.1, 0, 0, 0, -1])
            states.append(s.get_state())
    np.testing.assert_array_equal(states[0], states[1])


def test_poses_depend_on_the_init_state(scene_sim):
    def added_xy(init):
        scene_sim.reset(TASK, init, scene="clutter-2", warmup=False)
        b = scene_sim.other_object_bounds()
        return np.array([(b[o.name][0] + b[o.name][1])[:2] / 2 for o in scene_sim.scene.added])

    a, b, c = added_xy(1), added_xy(2), added_xy(1)
    np.testing.assert_array_equal(a, c)
    assert np.abs(a - b).max() > 0.01


def _mean_brightness(s, scene):
    s.reset(TASK, 0, scene=scene)
    return float(s.observe(pixels=True)[K.IMAGE].mean())


def test_illumination_darkens_and_brightens(scene_sim):
    clean = _mean_brightness(scene_sim, None)
    dark = _mean_brightness(scene_sim, "illumination-5")  # severity 4, dark
    bright = _mean_brightness(scene_sim, "illumination-6")  # severity 5, bright
    assert get_scene("illumination-5").get("illumination").options["mode"] == "dark"
    assert dark < 0.7 * clean < clean < bright


def test_visual_shift_moves_the_agentview_camera_only(scene_sim):
    scene_sim.reset(TASK, 0)
    raw = scene_sim.raw_env.env.sim.model
    cam = raw.camera_name2id("agentview")
    pos0, fov0 = raw.cam_pos[cam].copy(), float(raw.cam_fovy[cam])
    wrist0 = raw.cam_pos[raw.camera_name2id("robot0_eye_in_hand")].copy()
    clean_img = scene_sim.observe(pixels=True)[K.IMAGE].astype(float)
    scene_sim.reset(TASK, 0, scene="visual-shift-6")
    raw = scene_sim.raw_env.env.sim.model
    assert np.linalg.norm(raw.cam_pos[cam] - pos0) == pytest.approx(0.10, abs=1e-6)
    assert abs(float(raw.cam_fovy[cam]) - fov0) == pytest.approx(10.0)
    np.testing.assert_allclose(raw.cam_pos[raw.camera_name2id("robot0_eye_in_hand")], wrist0)
    img = scene_sim.observe(pixels=True)[K.IMAGE].astype(float)
    assert np.abs(img - clean_img).mean() > 20.0
    # a second reset re-applies from the originals: no drift
    scene_sim.reset(TASK, 1, scene="visual-shift-6")
    assert np.linalg.norm(raw.cam_pos[cam] - pos0) == pytest.approx(0.10, abs=1e-6)


def test_switching_back_to_clean_restores_the_clean_scene(scene_sim, sim):
    scene_sim.reset(TASK, 2, scene="clutter-1")
    scene_sim.reset(TASK, 2)
    sim.reset(TASK, 2)
    assert scene_sim.scene is None
    np.testing.assert_array_equal(scene_sim.get_state(), sim.get_state())


#: sha256 (first 16 hex) of the placed state (warm-up off) and of the look (agentview camera, lights,
#: material colours, rounded to 1e-9), as the revision that ran the published LIBERO-Challenge
#: sweeps built them. A change here changes the benchmark: it needs a reason found with the
#: privileged expert and the feasibility table rerun (see the README). The look is rounded
#: because its rotations are not bit-identical across CPUs: on the machine of 2026-12-17 the five
#: states and four of the five looks hashed exactly as on the sweep's machine, and hard-03's look
#: differed in its last bits (the rounded digests were taken there).
SCENE_DIGESTS = {
    ("hard-03", "butter", 0): ("6f222bb967758b13", "995a242ce3d4c65d"),
    ("medium-06", "ketchup", 5): ("46edfaf6c670ccc0", "5a9c0fda5db4c492"),
    ("hard-08", "chocolate_pudding", 1): ("fdad5ce2ce527c63", "da98e517d349f5c6"),
    ("visual-shift-5", "milk", 2): ("484194ce1865cb08", "93547a4e70ec1685"),
    ("obstruction-6", "cream_cheese", 3): ("c36d4e27d9543486", "9f926fa2ca0634e5"),
}


def test_scenes_are_bit_identical_to_the_ones_the_sweeps_ran(scene_sim):
    import hashlib

    def digest(a):
        return hashlib.sha256(np.ascontiguousarray(a).tobytes()).hexdigest()[:16]

    for (scene, task, init), (state_d, look_d) in SCENE_DIGESTS.items():
        scene_sim.reset(task, init, scene=scene, warmup=False)
        raw = scene_sim.raw_env.env.sim.model._model
        cam = raw.camera("agentview").id
        look = np.round(np.r_[raw.cam_pos[cam], raw.cam_quat[cam], raw.light_dir.ravel(), raw.light_diffuse.ravel(),
                              raw.mat_rgba.ravel()], 9)
        assert (digest(scene_sim.get_state()), digest(look)) == (state_d, look_d), (scene, task, init)
