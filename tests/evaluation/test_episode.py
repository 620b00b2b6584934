"""Episode runner: GloVLA and FullVLA through the same loop, with privileged stand-in policies."""

import numpy as np
import pytest

from glovla import constants as K
from glovla.control.transport import TransportConfig, coverage_bound
from glovla.evaluation.episode import EpisodeConfig, run_episode
from glovla.expert import ScriptedExpert
from glovla.policies.oracle import OracleLocalPolicy

pytestmark = pytest.mark.sim


def _oracles(sim, reads_pixels=False):
    return {r: OracleLocalPolicy(sim, r, seed=1, reads_pixels=reads_pixels) for r in ("grasp", "place")}


def test_glovla_with_oracle_local_policies_runs_all_four_modes(sim):
    # stand-ins that cost a learned policy's frames: the runner renders for them as for a VLA
    rec = run_episode(sim, "alphabet_soup", 0, _oracles(sim, reads_pixels=True), EpisodeConfig(method="glovla"))
    assert rec["error"] is None and rec["success"], rec
    assert [m for _, m in rec["mode_timeline"]] == ["app", "grasp", "trans", "place"]
    spm = rec["steps_per_mode"]
    assert sum(spm.values()) == rec["steps"] and all(spm[m] > 0 for m in ("app", "grasp", "trans", "place"))
    # the oracle returns H = 1 chunks: one query per learned step, two renders per query, none otherwise
    assert rec["policy_queries"] == spm["grasp"] + spm["place"]
    assert rec["renders"] == 2 * rec["policy_queries"]
    cfg = TransportConfig()
    for h in rec["handoffs"]:
        if h["guard"] == "handoff":  # Eq. 12 with eta = 0 in simulation
            delta = cfg.delta_o() if h["mode"] == "app" else cfg.delta_b()
            assert h["error"] <= cfg.epsilon
            assert h["center_distance"] <= coverage_bound(cfg.epsilon, 0.0, delta) + 1e-9
    # the oracle as it is by default reads no pixels: the same episode without a single frame
    bare = run_episode(sim, "alphabet_soup", 0, _oracles(sim), EpisodeConfig(method="glovla"))
    assert bare["renders"] == 0 and bare["policy_queries"] == rec["policy_queries"]
    for key in ("success", "steps", "steps_per_mode", "mode_timeline", "handoffs", "contacts"):
        assert bare[key] == rec[key], key


def test_fullvla_runs_one_policy_with_the_original_instruction(sim):
    seen = []

    class Spy(ScriptedExpert):
        def infer(self, obs):
            seen.append((obs["prompt"], K.IMAGE in obs, K.WRIST_IMAGE in obs))
            return super().infer(obs)

    rec = run_episode(sim, "milk", 1, {"full": Spy(sim, seed=3)}, EpisodeConfig(method="fullvla"))
    assert rec["success"] and rec["error"] is None
    assert rec["steps_per_mode"] == {"full": rec["steps"]}
    # the expert reads the simulator's state, not pixels: queried every step, no frame rendered
    assert rec["policy_queries"] == rec["steps"] and rec["renders"] == 0
    assert set(seen) == {("pick up the milk and place it in the basket", False, False)}
    seen.clear()
    rec = run_episode(sim, "milk", 1, {"full": Spy(sim, seed=3, reads_pixels=True)}, EpisodeConfig(method="fullvla",
                      max_steps=10))
    assert rec["policy_queries"] == 10 and rec["renders"] == 20  # two cameras per query
    assert set(seen) == {("pick up the milk and place it in the basket", True, True)}


def test_fullvla_chunks_execute_n_act_actions_per_query(sim):
    class Still:
        def infer(self, obs):
            return {"actions": np.tile([0, 0, 0, 0, 0, 0, -1.0], (10, 1))}

        def reset(self):
            pass

    rec = run_episode(sim, "butter", 0, {"full": Still()}, EpisodeConfig(method="fullvla", max_steps=40))
    assert not rec["success"] and rec["steps"] == 40
    assert rec["policy_queries"] == 5  # 40 steps / n_act = 8


def test_a_policy_returning_nan_is_recorded_as_an_error(sim):
    class Broken:
        def infer(self, obs):
            return {"actions": np.full((4, 7), np.nan)}

        def reset(self):
            pass

    rec = run_episode(sim, "ketchup", 0, {"grasp": Broken(), "place": Broken()}, EpisodeConfig(method="glovla"))
    assert rec["success"] is False
    assert "non-finite" in rec["error"] and rec["steps_per_mode"]["app"] > 0


def test_missing_policy_is_a_clear_error(sim):
    rec = run_episode(sim, "ketchup", 0, {"full": object()}, EpisodeConfig(method="glovla"))
    assert "missing ['grasp', 'place']" in rec["error"]


def _block(sim, obstacle: str, frac: float):
    """``sim.reset`` that then moves ``obstacle`` onto the floor-plane line from the target to the basket."""
    reset = sim.reset

    def moved(*args, **kwargs):
        reset(*args, **kwargs)
        env = sim.raw_env.env
        t, b = sim.object_center(), sim.basket_center()
        joint = env.objects_dict[obstacle].joints[-1]
        q = np.array(env.sim.data.get_joint_qpos(joint))
        q[:2] = t[:2] + frac * (b[:2] - t[:2])
        env.sim.data.set_joint_qpos(joint, q)
        env.sim.forward()
        return sim.observe()

    return moved


def test_the_clearance_planner_lifts_over_a_moved_obstacle_and_hands_off_where_the_straight_law_does(sim, monkeypatch):
    from glovla.control.planning import PlannerConfig, path_is_free

    monkeypatch.setattr(sim, "reset", _block(sim, "milk_1", 0.35))
    runs = {p: run_episode(sim, "alphabet_soup", 0, _oracles(sim), EpisodeConfig(transport=TransportConfig(planner=p)))
            for p in ("straight", "clearance")}
    straight, planned = runs["straight"], runs["clearance"]
    assert straight["success"] and planned["success"] and planned["error"] is None
    assert straight["paths"] == [] and [p["mode"] for p in planned["paths"]] == ["app", "trans"]
    up, *rest = [np.array(w) for w in planned["paths"][1]["waypoints"]]  # the carton stands in the way
    assert len(rest) >= 1 and up[2] > 0.2  # first straight up (above where the can was lifted), then on
    for path, h in zip(planned["paths"], planned["handoffs"]):
        np.testing.assert_allclose(path["waypoints"][-1], h["target"], atol=1e-5)  # the same handoff points
    # the transport plan's legs clear the inflated carton for a can hanging 0.07 m under the hand
    milk = sim.body_boxes()["milk_1"].bounds(sim.raw_env.env.sim.data)
    assert path_is_free(up, rest, [milk], PlannerConfig(), below=0.07)
    assert not path_is_free(up - np.array([0, 0, up[2] - 0.12]), rest, [milk], PlannerConfig(), below=0.07)
    for rec in (straight, planned):
        assert "milk_1" not in rec["contacts"]["objects"]


def test_contacts_count_the_steps_the_robot_touches_another_object(sim):
    class IntoTheMilk:
        """Drives the open gripper down onto the milk carton (a non-target object of alphabet soup)."""

        def infer(self, obs):
            milk = sim.body_boxes()["milk_1"].center(sim.raw_env.env.sim.data)
            a = np.zeros((1, 7))
            a[0, :3] = np.clip((milk - obs["eef_pos"]) / 0.05, -1, 1)
            a[0, 6] = -1.0
            return {"actions": a}

        def reset(self):
            pass

    rec = run_episode(sim, "alphabet_soup", 0, {"full": IntoTheMilk()}, EpisodeConfig(method="fullvla", max_steps=80))
    assert rec["error"] is None and not rec["success"]
    assert "milk_1" in rec["contacts"]["objects"] and 5 <= rec["contacts"]["steps"] <= 80
    assert "alphabet_soup_1" not in rec["contacts"]["objects"] and "basket_1" not in rec["contacts"]["objects"]
    assert rec["contacts"]["steps_by_mode"] == {"full": rec["contacts"]["steps"]}
    clean = run_episode(sim, "alphabet_soup", 0, _oracles(sim), EpisodeConfig(method="glovla"))
    assert clean["contacts"]["steps"] < 10 and "alphabet_soup_1" not in clean["contacts"]["objects"]
    assert sum(clean["contacts"]["steps_by_mode"].values()) == clean["contacts"]["steps"]
    assert set(clean["contacts"]["steps_by_mode"]) <= {"app", "grasp", "trans", "place"}


def test_the_clearance_handoff_slides_away_from_the_neighbour_the_expert_avoids(sim):
    """Cream cheese at official init 1 stands beside the tomato sauce: the expert grasps 1 cm off
    center there, and so does the clearance handoff (same rule, its own reads of the scene); at
    init 0 nothing is near and both hand off at the center."""
    from glovla.expert.scripted import ScriptedExpert

    cfg = EpisodeConfig(method="glovla", transport=TransportConfig(handoff="clearance", N_grasp=1), max_steps=60)
    shifts = {}
    for init in (0, 1):
        rec = run_episode(sim, "cream_cheese", init, _oracles(sim), cfg)
        assert rec["error"] is None, rec["traceback"]
        app = [h for h in rec["handoffs"] if h["mode"] == "app"][0]
        shifts[init] = np.array(app["shift"])
        np.testing.assert_allclose(np.array(app["target"]) - np.array(app["center"]),
                                   [*shifts[init], TransportConfig().z_g], atol=1e-9)
        sim.reset("cream_cheese", init)
        ex = ScriptedExpert(sim, seed=0)
        ex.infer(sim.observe())  # the expert chooses its grasp point on its first call
        np.testing.assert_allclose(shifts[init], ex.grasp_shift, atol=1e-4)
    assert not shifts[0].any()
    assert abs(shifts[1][0]) == pytest.approx(0.01, abs=1e-4) and abs(shifts[1][1]) < 1e-3


def test_the_release_place_height_carries_a_tall_carton_higher_and_a_can_at_z_p(sim):
    """Orange juice's carton hangs ~0.1 m under the hand: z_p rises until its bottom is 5 cm over
    the basket rim (where the demos release); alphabet soup's can stays at (or within a few mm
    of) the fixed z_p."""
    cfg = EpisodeConfig(method="glovla", transport=TransportConfig(place_height="release"), max_steps=120)
    z = {}
    for task in ("orange_juice", "alphabet_soup"):
        rec = run_episode(sim, task, 0, _oracles(sim), cfg)
        assert rec["error"] is None, rec["traceback"]
        place = [h for h in rec["handoffs"] if h["mode"] == "trans"][0]
        z[task] = place["z_p"]
        np.testing.assert_allclose(place["target"][2] - place["center"][2], z[task], atol=1e-9)
    assert z["alphabet_soup"] == pytest.approx(TransportConfig().z_p, abs=0.005)  # hangs ~0.06 m: at z_p
    assert 0.21 < z["orange_juice"] < 0.25  # the demos release the carton at 0.236 +- 0.008 m
    # from the centers alone (LIBERO-Object's floor at z 0, privileged centers): the same heights
    cfg = EpisodeConfig(method="glovla", transport=TransportConfig(place_height="release_estimated"), max_steps=120)
    for task in ("orange_juice", "alphabet_soup"):
        rec = run_episode(sim, task, 0, _oracles(sim), cfg)
        assert rec["error"] is None, rec["traceback"]
        place = [h for h in rec["handoffs"] if h["mode"] == "trans"][0]
        assert place["z_p"] == pytest.approx(z[task], abs=0.003), task


def test_recovery_catches_a_grasp_that_closes_on_nothing_from_the_simulated_fingers(sim):
    """A grasp policy that shuts the gripper at the handoff point, 12 cm above the can: the real
    finger readings fall under EMPTY_GRASP_APERTURE_M and the closed check retries within a few
    chunks, not after N_grasp; the oracle's grasp, which closes on the can, is never cut short."""
    from glovla.constants import EMPTY_GRASP_STEPS

    class ShutAtOnce:
        def infer(self, obs):
            return {"actions": np.tile([0, 0, 0, 0, 0, 0, 1.0], (8, 1))}

        def reset(self):
            pass

    transport = TransportConfig(recovery=1, grasp_check="closed")
    policies = {**_oracles(sim), "grasp": ShutAtOnce()}
    rec = run_episode(sim, "alphabet_soup", 0, policies, EpisodeConfig(method="glovla", transport=transport,
                                                                        max_steps=90))
    assert rec["error"] is None
    grasp_entry = next(e["t"] for e in rec["exits"] if e["mode"] == "app")
    retry = rec["retries"][0]
    assert retry["check"] == "grasp: closed on nothing" and retry["to"] == "app"
    assert EMPTY_GRASP_STEPS < retry["t"] - grasp_entry < 40 < transport.N_grasp
    held = run_episode(sim, "alphabet_soup", 0, _oracles(sim), EpisodeConfig(method="glovla", transport=transport,
                                                                             max_steps=60))
    assert [e["guard"] for e in held["exits"]][:2] == ["handoff", "lift"] and held["retries"] == []
