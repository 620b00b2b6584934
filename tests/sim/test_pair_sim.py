"""Two-object tasks in the simulator: LIBERO parses the rewritten BDDL, its predicate needs both
targets in the basket, the expert takes them in turn, and GloVLA sequences its stages."""

import numpy as np
import pytest

from glovla import constants as K
from glovla.evaluation.episode import EpisodeConfig, run_episode
from glovla.expert.rollout import run_expert_episode
from glovla.policies.oracle import OracleLocalPolicy

pytestmark = pytest.mark.sim

PAIR = "cream_cheese+alphabet_soup"


def _drop_into_basket(sim, name, dy):
    """Put ``name`` 5 cm above the basket center (shifted by ``dy`` m in y) and let it fall."""
    inner = sim.raw_env.env
    start, _ = inner.sim.model.get_joint_qpos_addr(f"{name}_joint0")
    inner.sim.data.qpos[start:start + 3] = sim.basket_center() + np.array([0.0, dy, 0.05])
    inner.sim.forward()
    for _ in range(30):
        sim.step([0.0] * 6 + [-1.0])


def test_the_predicate_needs_both_targets_in_the_basket(sim):
    obs = sim.reset(PAIR, 0)
    assert obs[K.PROMPT] == "put both the cream cheese box and the alphabet soup in the basket"
    assert obs[K.TARGET_CENTERS].shape == (2, 3) and obs[K.PLACED].tolist() == [False, False]
    np.testing.assert_allclose(obs[K.TARGET_CENTERS][0], obs[K.OBJECT_CENTER])
    _drop_into_basket(sim, "cream_cheese_1", -0.05)
    assert sim.placed() == (True, False) and not sim.success()
    _drop_into_basket(sim, "alphabet_soup_1", 0.05)
    assert sim.placed() == (True, True) and sim.success()
    sim.set_target("alphabet_soup_1")
    np.testing.assert_allclose(sim.object_center(), sim.target_centers()[1])
    assert "cream_cheese_1" in sim.other_object_bounds() and "alphabet_soup_1" not in sim.other_object_bounds()
    with pytest.raises(KeyError, match="not a target"):
        sim.set_target("milk_1")
    sim.reset(PAIR, 0)
    assert sim.target == "cream_cheese_1"  # an episode starts with its first target
    obs = sim.reset("cream_cheese", 0)
    assert K.PLACED not in obs and K.TARGET_CENTERS not in obs  # single-object tasks: as before


def test_the_expert_takes_the_targets_in_turn(sim):
    result, traj = run_expert_episode(sim, PAIR, 0, seed=0, record=True)
    assert result["success"] and result["targets_started"] == 2 and len(result["target_params"]) == 2
    idx = np.asarray(traj.target_index)
    assert idx[0] == 0 and idx[-1] == 1 and np.all(np.diff(idx) >= 0)  # one switch, forward
    switch = int(np.argmax(idx == 1))
    c = np.asarray(traj.object_center)  # the recorded c_o follows the current target
    assert np.linalg.norm(c[switch] - c[switch - 1]) > 0.05
    assert result["steps"] > 200  # two pick-and-places (one takes ~115 steps)


def test_glovla_sequences_two_stages_with_oracle_local_policies(sim):
    policies = {"grasp": OracleLocalPolicy(sim, "grasp", seed=0), "place": OracleLocalPolicy(sim, "place", seed=0)}
    r = run_episode(sim, PAIR, 0, policies, EpisodeConfig(method="glovla"), seed=0)
    assert r["error"] is None and r["success"] and r["suite"] == "libero_object_pairs"
    places = [(e["object"], e["guard"]) for e in r["exits"] if e["mode"] == "place"]
    assert places[0] == ("cream_cheese_1", "success")  # its own predicate ended the first stage
    assert [h["object"] for h in r["handoffs"]] == ["cream_cheese_1"] * 2 + ["alphabet_soup_1"] * 2
    # the place handoffs aim at the two basket slots, 0.10 m apart along y
    trans = [h["target"] for h in r["handoffs"] if h["mode"] == "trans"]
    assert trans[1][1] - trans[0][1] == pytest.approx(K.BASKET_SLOT_SPACING_M, abs=0.01)


def test_a_pair_demo_is_cut_into_one_grasp_and_one_place_clip_per_target(tmp_path):
    import h5py

    from glovla.expert.rollout import generate_demos
    from glovla.extraction.dataset import extract
    from glovla.extraction.rules import ExtractionConfig
    from glovla.policies.vla.data import load_episodes

    pair = "tomato_sauce+milk"  # the expert's first try succeeds here (init state 0, 253 steps): one episode
    path, results = generate_demos(pair, 1, tmp_path / "demos", image_size=32, seed=0, progress=False)
    assert [r["success"] for r in results] == [True]
    # r_b 0.30 m as the shipped clips: the hand places the tall milk carton at its basket point
    # more than 0.20 m from the basket's center, so with 0.20 m its place clip would not exist
    m = extract([path], tmp_path / "clips", ExtractionConfig(r_b=0.30), progress=False)
    rows = m["demos"]
    assert [r["target"] for r in rows] == ["tomato_sauce_1", "milk_1"] and all(r["retained"] for r in rows)
    (a0, b0), (a1, b1) = rows[0]["segment"], rows[1]["segment"]
    assert a0 == 0 and b0 == a1 and a1 < b1
    for r in rows:  # each clip lies inside its own target's segment
        a, b = r["segment"]
        assert a <= r["t_g0"] < r["t_g1"] <= r["t_p0"] < r["t_p1"] <= b
    with h5py.File(tmp_path / "clips/grasp_clips.hdf5", "r") as f:
        assert [f[f"data/demo_{i}"].attrs["instruction"] for i in range(2)] == \
            ["pick up the tomato sauce", "pick up the milk"]
        # the second grasp starts where the first object's place ended: the hand comes from the basket
        assert f["data/demo_1"].attrs["t0"] >= rows[0]["t_p1"]
    ep = load_episodes([path])  # a FullVLA trains on the whole pair demo, with the pair's instruction
    assert ep.instructions == ["put both the tomato sauce and the milk in the basket"]


def test_libero_10_s_own_basket_task_loads_with_its_goal_and_the_expert_solves_it(sim):
    task = "libero_10:alphabet_soup+cream_cheese"
    obs = sim.reset(task, 1)
    assert obs[K.PROMPT] == "put both the alphabet soup and the cream cheese box in the basket"
    assert obs[K.PLACED].tolist() == [False, False] and not sim.success()
    assert obs[K.OBJECT_CENTER][2] > 0.3  # on the living-room table, not the floor
    result, _ = run_expert_episode(sim, task, 1, seed=0)
    assert result["success"] and result["targets_started"] == 2
