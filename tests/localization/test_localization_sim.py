"""Localizers in the simulator: the depth back-projection's accuracy, a segmentation server end to end,
and the localization error in a GloVLA episode's record."""

import numpy as np
import pytest

from glovla import constants as K
from glovla.evaluation.episode import EpisodeConfig, run_episode
from glovla.localization import make_localizer
from glovla.policies.factory import make_policies

pytestmark = pytest.mark.sim


@pytest.mark.parametrize("task", ["alphabet_soup", "butter", "milk"])
def test_depth_localizer_finds_both_centers_within_2_5_cm_on_clean_scenes(sim, task):
    obs = sim.reset(task, 0)
    loc = make_localizer("depth")
    loc.reset(sim, 0)
    est = loc.localize(obs, sim)
    assert est.confidence == 1.0
    assert np.linalg.norm(est.object_center - obs[K.OBJECT_CENTER]) < 0.025
    assert np.linalg.norm(est.basket_center - obs[K.BASKET_CENTER]) < 0.025


def test_segmenter_localizer_uses_the_servers_masks(sim, fake_server):
    obs = sim.reset("ketchup", 0)
    frame = sim.render_depth_segmentation("agentview", 128)
    truth = {"ketchup": frame["body"] == sim.body_id("ketchup_1"), "basket": frame["body"] == sim.body_id("basket_1")}
    asked = []

    def reply(req):
        asked.append(req["queries"])
        assert np.array_equal(req["image"], frame["rgb"])  # the agentview the depth belongs to
        return {"masks": np.stack([truth[q] for q in req["queries"]]), "scores": np.ones(len(req["queries"]))}

    with fake_server(reply) as port:
        loc = make_localizer(f"segmenter://127.0.0.1:{port}")
        loc.reset(sim, 0)
        est = loc.localize(obs, sim)
        loc.client.close()
    assert asked == [["ketchup", "basket"]]
    depth = make_localizer("depth")
    depth.reset(sim, 0)
    ref = depth.localize(obs, sim)
    np.testing.assert_allclose(est.object_center, ref.object_center)  # same masks, same centers
    np.testing.assert_allclose(est.basket_center, ref.basket_center)


def test_a_noisy_episode_records_its_error_at_each_handoff(sim):
    policies = make_policies("glovla", "oracle", sim, seed=0)
    rec = run_episode(sim, "milk", 0, policies, EpisodeConfig(localizer="noisy:2"), seed=3)
    assert rec["localizer"] == "noisy:2" and rec["error"] is None
    errs = [h["localization_error"] for h in rec["handoffs"]]
    assert len(errs) == 2 and all(0 < e < 0.12 for e in errs)
    for h in rec["handoffs"]:
        assert np.linalg.norm(np.subtract(h["center"], h["true_center"])) == pytest.approx(h["localization_error"])
    clean = run_episode(sim, "milk", 0, policies, EpisodeConfig(), seed=3)
    assert clean["localizer"] is None and "localization_error" not in clean["handoffs"][0]


def test_learned_localizer_frames_label_what_the_camera_sees(sim, monkeypatch):
    from glovla.localization import frames as fr

    classes = fr.suite_classes(range(10))
    assert len(classes) == 11 and "basket" in classes and "alphabet_soup" in classes
    base = sim.reset("butter", 0)
    steps = []
    real_step = sim.step
    monkeypatch.setattr(sim, "step", lambda a: (steps.append(1), real_step(a))[1])
    d = fr.render_shard(sim, "butter", "clean", classes, fr.FrameConfig(train_states=1, per_state=3, max_steps=60))
    monkeypatch.undo()
    assert d["image"].shape == (3, 128, 128, 3) and d["t"][0] == 0
    assert len(steps) == max(d["t"]) < 59  # the expert stops at the last capture, not at max_steps
    # the layout was perturbed: the target starts elsewhere than the official init state puts it
    butter = classes.index("butter")
    assert np.linalg.norm(d["center"][0, butter, :2] - base[K.OBJECT_CENTER][:2]) > 1e-3
    # labels of a perturbed layout: no footprints overlap; visible centers project inside the
    # frame, near the middle of their segmentation mask
    sim.reset("ketchup", 3)
    assert fr.perturb_layout(sim, np.random.default_rng(0), 0.06, 45.0) >= 1
    boxes = [b.bounds(sim.raw_env.env.sim.data) for b in sim.body_boxes().values()]
    for i, (lo, hi) in enumerate(boxes):
        assert not fr._overlaps(lo, hi, boxes[:i] + boxes[i + 1:], 0.0)
    lab = fr.labels(sim, classes, "agentview", 128)
    seg = sim.render_depth_segmentation("agentview", 128)["body"]
    uv = fr.project(lab["center"], lab["K"], lab["cam_to_world"])
    names = {fr.category(n): n for n in sim.body_boxes()}
    assert lab["visible"].sum() >= 5
    for c in np.flatnonzero(lab["visible"]):
        assert 0 <= uv[c, 0] < 128 and 0 <= uv[c, 1] < 128
        rows, cols = np.nonzero(seg == sim.body_id(names[classes[c]]))
        assert np.hypot(cols.mean() + 0.5 - uv[c, 0], rows.mean() + 0.5 - uv[c, 1]) < 6.0, classes[c]
    np.testing.assert_array_equal(fr.opencv_frame(sim, "agentview", 128),
                                  sim.render_depth_segmentation("agentview", 128)["rgb"])
    # the arena mask lines up with the frame: every visible object's center pixel is off the
    # arena, most of the frame is on it, and it is the policies' background mask flipped into
    # the frame's orientation
    assert lab["arena"].shape == (128, 128) and 0.5 < lab["arena"].mean() < 0.95
    for c in np.flatnonzero(lab["visible"]):
        assert not lab["arena"][int(uv[c, 1]), int(uv[c, 0])], classes[c]
    np.testing.assert_array_equal(lab["arena"], sim.background_mask("agentview", 128)[:, ::-1])
    assert d["arena"].shape == (3, 128, 128) and d["arena"].dtype == bool


@pytest.mark.parametrize("task,init", [("butter", 44), ("ketchup", 47), ("milk", 41)])
def test_the_shipped_learned_localizer_finds_both_centers_on_held_out_init_states(sim, task, init):
    obs = sim.reset(task, init)  # init states 40-49 were never rendered for its training
    loc = make_localizer("learned")
    loc.reset(sim, 0)
    est = loc.localize(obs, sim)
    assert loc.period == 8 and 0.5 < est.confidence <= 1.0
    assert np.linalg.norm(est.object_center - obs[K.OBJECT_CENTER]) < 0.015  # measured 0.2-0.6 cm
    assert np.linalg.norm(est.basket_center - obs[K.BASKET_CENTER]) < 0.015


def test_a_learned_localizer_episode_records_its_error(sim):
    policies = make_policies("glovla", "oracle", sim, seed=0)
    rec = run_episode(sim, "ketchup", 40, policies, EpisodeConfig(localizer="learned"), seed=0)
    assert rec["localizer"] == "learned" and rec["error"] is None
    app = rec["handoffs"][0]
    assert app["mode"] == "app" and app["localization_error"] < 0.02


def test_the_randomized_look_moves_the_camera_by_the_configured_jitter(sim):
    """``camera_shift_m`` / ``camera_turn_deg`` reach the randomized look: with 0.10 m the frames'
    camera positions spread several cm from the nominal one, with the default 0.02 m they stay
    within 2 cm per axis."""
    from glovla.localization import frames as fr

    classes = fr.suite_classes(range(10))
    nominal = fr.render_shard(sim, "milk", "clean", classes, fr.FrameConfig(train_states=1, per_state=1, max_steps=2))
    p0 = nominal["cam_to_world"][0, :3, 3]
    spread = {}
    for shift in (0.02, 0.10):
        cfg = fr.FrameConfig(train_states=8, per_state=1, max_steps=2, camera_shift_m=shift, camera_turn_deg=15.0)
        d = fr.render_shard(sim, "milk", "randomized", classes, cfg)  # init states 1, 3, 5, 7
        spread[shift] = np.abs(d["cam_to_world"][:, :3, 3] - p0).max()
    assert 0.0 < spread[0.02] <= 0.02 + 1e-9 and 0.03 < spread[0.10] <= 0.10 + 1e-9
