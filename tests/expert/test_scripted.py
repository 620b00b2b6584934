"""The scripted expert: success on a few init states, seeded variation, reproducibility."""

import numpy as np
import pytest

from glovla.expert import ScriptedExpert
from glovla.expert.rollout import episode_seed, run_expert_episode, summarize


@pytest.mark.sim
@pytest.mark.parametrize("task, init_index", [("alphabet_soup", 0), ("cream_cheese", 1), ("milk", 5)])
def test_expert_succeeds(sim, task, init_index):
    result, _ = run_expert_episode(sim, task, init_index, seed=episode_seed(0, 0, init_index))
    assert result["success"], result
    assert result["steps"] < 280


@pytest.mark.sim
def test_no_stall_on_a_tall_object(sim):
    """ketchup init 0: aimed at 45-65 % of its height, the palm landed on the bottle's top and the
    descent slid there for its whole budget (60 steps) before a timed close. The grasp depth
    limit stops the grip site 0.02 m below the top; the old behaviour is one override away."""
    from glovla.expert.scripted import ExpertConfig

    def descend_steps(config):
        sim.reset("ketchup", 0)
        ex = ScriptedExpert(sim, seed=0, config=config)
        obs = sim.observe()
        for _ in range(150):
            sim.step(ex.infer(obs)["actions"][0])
            obs = sim.observe()
            if ex.phase == "lift":
                break
        return ex.phase_log.count("descend")

    assert descend_steps(ExpertConfig()) < 20
    assert descend_steps(ExpertConfig(max_grasp_depth_m=float("inf"))) >= ExpertConfig().phase_budget


@pytest.mark.sim
def test_same_seed_reproduces_a_demo_and_other_seeds_vary(sim):
    a, ta = run_expert_episode(sim, "butter", 0, seed=11, record=True)
    b, tb = run_expert_episode(sim, "butter", 0, seed=11, record=True)
    c, tc = run_expert_episode(sim, "butter", 0, seed=12, record=True)
    np.testing.assert_array_equal(ta.arrays()["actions"], tb.arrays()["actions"])
    assert a["params"] == b["params"] and a["params"] != c["params"]
    n = min(len(ta.actions), len(tc.actions))
    assert np.abs(ta.arrays()["actions"][:n] - tc.arrays()["actions"][:n]).max() > 0.05


def test_expert_params_stay_in_their_ranges():
    from glovla.expert.scripted import ExpertConfig

    cfg = ExpertConfig()
    for seed in range(20):
        e = ScriptedExpert(sim=None, seed=seed, config=cfg)
        lo, hi = cfg.speed_range
        assert lo <= e.params["speed"] <= hi
        lo, hi = cfg.grasp_height_frac_range
        assert lo <= e.params["grasp_height_frac"] <= hi


def test_episode_seed_depends_on_all_three_parts_only():
    # literal values: recorded episodes are matched to their seeds across versions and machines
    assert (episode_seed(0, 1, 2), episode_seed(7, 3, 49)) == (3884055042, 2257435976)
    assert len({episode_seed(0, 1, 2), episode_seed(1, 1, 2), episode_seed(0, 2, 2), episode_seed(0, 1, 3)}) == 4


def test_summarize_counts_per_task():
    rows = [{"task": "a", "success": True, "steps": 100}, {"task": "a", "success": False, "steps": 280},
            {"task": "b", "success": True, "steps": 120}]
    t = summarize(rows)
    assert t["a"] == {"episodes": 2, "successes": 1, "success_rate": 0.5, "mean_steps": 190.0}
    assert t["b"]["success_rate"] == 1.0


def test_the_phase_table_has_every_phase_in_order_and_only_done_never_ends():
    from glovla.expert.scripted import _NEXT_PHASE, _PHASE_TABLE, _PHASES

    assert list(_PHASE_TABLE) == list(_PHASES)
    assert [p for p, row in _PHASE_TABLE.items() if row.ends is None] == ["done"]
    p, order = "via", ["via"]
    while p in _NEXT_PHASE:
        p = _NEXT_PHASE[p]
        order.append(p)
    assert order == list(_PHASES)
