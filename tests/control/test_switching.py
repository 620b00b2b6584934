"""Hybrid switching policy (Eqs. 10-11) with fake local policies and hand-made observations.

Scene: object resting at (0, 0, 0.02), basket at (0.3, 0, 0.05). With the default offsets the
controller targets are p^h_o = (0, 0, 0.12) and p^h_b = (0.3, 0, 0.20); epsilon = 0.01 m (the default).
"""

import numpy as np
import pytest

from glovla.constants import BASKET_CENTER, EEF_POS, GRIPPER_QPOS, OBJECT_CENTER, PROMPT
from glovla.control import HybridPolicy, Mode, TransportConfig

TASK = "pick up the alphabet soup and place it in the basket"
L_G, L_P = "pick up the alphabet soup", "place it in the basket"
FAR = (0.0, 0.0, 0.5)
AT_OBJECT = (0.0, 0.0, 0.13)  # 0.01 m from p^h_o
AT_BASKET = (0.3, 0.0, 0.2)
RESTING, LIFTED = 0.02, 0.08


class FakePolicy:
    """Chunks of H = 10: column 0 holds the marker, column 1 the row index / 10."""

    def __init__(self, marker):
        self.marker = marker
        self.prompts = []
        self.resets = 0

    def infer(self, obs):
        self.prompts.append(obs[PROMPT])
        actions = np.zeros((10, 7))
        actions[:, 0] = self.marker
        actions[:, 1] = np.arange(10) / 10
        return {"actions": actions}

    def reset(self):
        self.resets += 1


def obs(eef=FAR, object_z=RESTING):
    return {
        EEF_POS: np.array(eef), OBJECT_CENTER: np.array([0.0, 0.0, object_z]),
        BASKET_CENTER: np.array([0.3, 0.0, 0.05]), GRIPPER_QPOS: np.array([0.04, -0.04]), PROMPT: TASK,
    }


SCENE_CONFIG = {"z_g": 0.10, "z_p": 0.15, "N_grasp": 80, "N_place": 60}  # the values the scene above assumes


def make(**config):
    config = {**SCENE_CONFIG, **config}
    grasp, place = FakePolicy(0.5), FakePolicy(-0.5)
    policy = HybridPolicy(grasp, place, TransportConfig(**config), L_G, L_P)
    policy.reset(obs())
    return policy, grasp, place


def step(policy, o, success=False):
    policy.advance(o, success)
    return policy.act(o)


def test_modes_follow_app_grasp_trans_place_end():
    policy, grasp, place = make()
    a0 = step(policy, obs(FAR))  # t 0, app: error (0, 0, -0.38) m -> z clipped to -1, gripper open
    np.testing.assert_allclose(a0, [0, 0, -1, 0, 0, 0, -1])
    a1 = step(policy, obs(AT_OBJECT))  # t 1: p_ee in H_o -> grasp, queries pi_g
    assert policy.mode == "grasp" and a1[0] == 0.5
    step(policy, obs(AT_OBJECT))  # t 2: not lifted yet
    a3 = step(policy, obs(AT_OBJECT, LIFTED))  # t 3: lift -> trans; error (0.3, 0, 0.07) -> (1, 0, 1)
    np.testing.assert_allclose(a3, [1, 0, 1, 0, 0, 0, 1])
    a4 = step(policy, obs(AT_BASKET, LIFTED))  # t 4: p_ee in H_b -> place, queries pi_p
    assert policy.mode == "place" and a4[0] == -0.5
    policy.advance(obs(AT_BASKET, LIFTED), success=True)  # t 5: success -> end
    assert policy.done and policy.mode is Mode.END
    assert policy.mode_timeline == [(0, "app"), (1, "grasp"), (3, "trans"), (4, "place"), (5, "end")]
    assert [(e["t"], e["mode"], e["guard"]) for e in policy.exits] == [
        (1, "app", "handoff"), (3, "grasp", "lift"), (4, "trans", "handoff"), (5, "place", "success")]
    assert policy.steps_per_mode == {"app": 1, "grasp": 2, "trans": 1, "place": 1}
    assert policy.queries == 2 and len(grasp.prompts) == 1 and len(place.prompts) == 1
    assert [h["mode"] for h in policy.handoffs] == ["app", "trans"]
    h = policy.handoffs[0]
    assert (h["t"], h["guard"], h["p_ee"]) == (1, "handoff", [0.0, 0.0, 0.13])
    np.testing.assert_allclose(h["target"], [0.0, 0.0, 0.12])
    assert h["error"] == pytest.approx(0.01)


def test_spent_budgets_pass_control_on_without_ending_the_episode():
    policy, _, _ = make(N_app=3, N_grasp=1, N_trans=1, N_place=2)
    modes = []
    for _ in range(7):  # the end effector never moves and nothing is lifted
        modes.append(policy.advance(obs(FAR), success=False).value)
        assert not policy.done
        policy.act(obs(FAR))
    assert modes == ["app"] * 3 + ["grasp", "trans", "place", "place"]
    policy.advance(obs(FAR))
    assert policy.done
    assert policy.mode_timeline == [(0, "app"), (3, "grasp"), (4, "trans"), (5, "place"), (7, "end")]
    guards = [(h["mode"], h["t"], h["guard"]) for h in policy.handoffs]
    assert guards == [("app", 3, "budget"), ("trans", 5, "budget")]
    assert [(e["mode"], e["t"], e["guard"]) for e in policy.exits] == [
        ("app", 3, "budget"), ("grasp", 4, "budget"), ("trans", 5, "budget"), ("place", 7, "budget")]


def test_a_handoff_guard_is_reported_over_a_spent_budget():
    policy, _, _ = make(N_app=1)
    step(policy, obs(FAR))
    policy.advance(obs(AT_OBJECT))
    assert policy.handoffs[0]["guard"] == "handoff"


def test_learned_policy_is_requeried_on_mode_entry():
    policy, grasp, place = make()
    step(policy, obs(AT_OBJECT))  # t 0: enters grasp at once, queries pi_g (rows 0-7 queued)
    step(policy, obs(AT_OBJECT))
    step(policy, obs(AT_OBJECT))  # rows 0, 1, 2 executed; 5 left in the queue
    step(policy, obs(AT_OBJECT, LIFTED))  # t 3: lift -> trans
    assert policy.advance(obs(AT_BASKET, LIFTED)) == "place"  # t 4: H_b -> place
    assert policy.needs_pixels()
    a = policy.act(obs(AT_BASKET, LIFTED))
    assert (a[0], a[1]) == (-0.5, 0.0)  # pi_p's first row, not pi_g's leftovers
    assert policy.queries == 2


def test_one_step_can_pass_several_guards():
    policy, grasp, place = make()
    step(policy, obs(AT_OBJECT))  # t 0: app -> grasp
    a = step(policy, obs(AT_BASKET, LIFTED))  # t 1: lift -> trans, and already in H_b -> place
    assert policy.mode == "place" and a[0] == -0.5
    assert policy.mode_timeline == [(0, "app"), (0, "grasp"), (1, "trans"), (1, "place")]
    assert policy.steps_per_mode == {"app": 0, "grasp": 1, "trans": 0, "place": 1}


def test_twenty_grasp_steps_with_n_act_8_make_three_queries():
    policy, grasp, _ = make(n_act=8)
    rows = [step(policy, obs(AT_OBJECT))[1] for _ in range(20)]
    assert policy.queries == 3 and len(grasp.prompts) == 3
    np.testing.assert_allclose(rows, np.r_[np.arange(8), np.arange(8), np.arange(4)] / 10)
    assert policy.steps_per_mode["grasp"] == 20


def test_local_policies_get_the_phase_instruction_and_obs_is_not_modified():
    policy, grasp, place = make()
    o = obs(AT_OBJECT)
    step(policy, o)
    assert grasp.prompts == [L_G] and o[PROMPT] == TASK
    step(policy, obs(AT_OBJECT, LIFTED))
    step(policy, obs(AT_BASKET, LIFTED))
    assert place.prompts == [L_P]


def test_needs_pixels_only_before_a_query():
    policy, _, _ = make()
    policy.advance(obs(FAR))
    assert not policy.needs_pixels()  # app: controller only
    policy.act(obs(FAR))
    assert not policy.needs_pixels()  # still app before the guards of t 1 are applied
    policy.advance(obs(AT_OBJECT))
    assert policy.needs_pixels()  # entered grasp with an empty queue
    flags = []
    for _ in range(9):
        flags.append(policy.needs_pixels())
        policy.act(obs(AT_OBJECT))
        policy.advance(obs(AT_OBJECT))
    assert flags == [True] + [False] * 7 + [True]


def test_controller_uses_the_offsets_and_phase_gripper():
    policy, _, _ = make(rho_o=(0.01, 0.0), rho_b=(0.0, -0.02), K_p=2.0)
    # p^h_o = (0.01, 0, 0.12); error (0.01, 0, -0.38) m; * 2 / 0.05 -> (0.4, 0, -1)
    np.testing.assert_allclose(step(policy, obs(FAR)), [0.4, 0, -1, 0, 0, 0, -1])
    step(policy, obs((0.01, 0.0, 0.12)))  # enters grasp
    # p^h_b = (0.3, -0.02, 0.2); from (0.29, 0, 0.2): error (0.01, -0.02, 0) -> (0.4, -0.8, 0), closed
    np.testing.assert_allclose(step(policy, obs((0.29, 0.0, 0.2), LIFTED)), [0.4, -0.8, 0, 0, 0, 0, 1])


def test_reset_starts_a_fresh_episode():
    policy, grasp, place = make(N_app=1, N_grasp=1, N_trans=1, N_place=1)
    for _ in range(4):
        step(policy, obs(FAR))
    policy.advance(obs(FAR))
    assert policy.done
    with pytest.raises(RuntimeError, match="ended"):
        policy.act(obs(FAR))
    policy.reset(obs(object_z=0.1))
    assert (policy.mode, policy.t, policy.queries) == ("app", 0, 0)
    assert policy.mode_timeline == [(0, "app")] and policy.handoffs == []
    assert policy.rest_z == 0.1 and grasp.resets == 2 and place.resets == 2


def test_act_before_reset_is_an_error():
    policy = HybridPolicy(FakePolicy(0.5), FakePolicy(-0.5), TransportConfig(**SCENE_CONFIG), L_G, L_P)
    with pytest.raises(RuntimeError, match="reset"):
        policy.act(obs())


def test_constructor_and_observation_errors_name_the_culprit():
    with pytest.raises(TypeError, match="place_policy"):
        HybridPolicy(FakePolicy(0.5), object(), TransportConfig(**SCENE_CONFIG), L_G, L_P)
    with pytest.raises(ValueError, match="grasp_instruction"):
        HybridPolicy(FakePolicy(0.5), FakePolicy(-0.5), TransportConfig(**SCENE_CONFIG), "", L_P)
    policy, _, _ = make()
    step(policy, obs(AT_OBJECT))  # grasp
    o = obs(AT_OBJECT, LIFTED)
    del o[BASKET_CENTER]
    with pytest.raises(KeyError, match="basket_center"):
        policy.advance(o)  # lift -> trans, whose guard needs the basket center
    with pytest.raises(ValueError, match="eef_pos"):
        make()[0].advance({**obs(), EEF_POS: np.array([0.0, np.nan, 0.0])})


def test_without_recovery_a_failed_grasp_passes_on_as_before():
    policy, _, _ = make(N_grasp=2)
    step(policy, obs(AT_OBJECT))  # app -> grasp
    for _ in range(2):
        step(policy, obs(AT_OBJECT))  # never lifted
    assert policy.mode == "trans" and policy.retries == []


def test_a_failed_grasp_is_retried_from_the_handoff_point_at_most_k_times():
    low = (0.0, 0.0, 0.04)  # the hand down at the object, below H_o
    policy, grasp, _ = make(N_grasp=2, recovery=1)
    step(policy, obs(AT_OBJECT))  # t 0: app -> grasp (1 query)
    step(policy, obs(low))  # t 1
    a = step(policy, obs(low))  # t 2: grasp budget spent -> back to app: the controller acts
    assert policy.mode == "app" and a[-1] == -1 and a[2] > 0  # controller: up to p^h_o, gripper open
    assert policy.retries == [{"t": 2, "mode": "grasp", "check": "grasp: no lift", "to": "app"}]
    step(policy, obs(AT_OBJECT))  # t 3: in H_o again -> grasp, pi_g queried anew
    assert policy.mode == "grasp" and len(grasp.prompts) == 2
    step(policy, obs(low))
    step(policy, obs(low))  # the second grasp fails too: no retry left -> trans
    assert policy.mode == "trans" and len(policy.retries) == 1
    assert [e["guard"] for e in policy.exits] == ["handoff", "budget", "handoff", "budget"]


def test_the_closed_check_retries_a_grasp_whose_fingers_closed_on_nothing_before_its_budget():
    from glovla.constants import EMPTY_GRASP_STEPS

    low = (0.0, 0.0, 0.04)

    def fingers(o, gap):  # each finger ``gap`` m from closed
        return {**o, GRIPPER_QPOS: np.array([gap, -gap])}

    policy, grasp, _ = make(N_grasp=100, recovery=1, grasp_check="closed")
    step(policy, obs(AT_OBJECT))  # t 0: app -> grasp
    for _ in range(5):
        step(policy, fingers(obs(low), 0.0005))  # closed on nothing, 5 steps
    step(policy, fingers(obs(low), 0.01))  # 10 mm: not closed, the count starts over
    for _ in range(EMPTY_GRASP_STEPS):
        step(policy, fingers(obs(low), 0.0005))
    assert policy.mode == "grasp"  # EMPTY_GRASP_STEPS readings: t - t0 = EMPTY_GRASP_STEPS - 1
    step(policy, fingers(obs(low), 0.0005))
    assert policy.mode == "app" and policy.t == 16  # long before the 100-step budget
    assert policy.retries == [{"t": 15, "mode": "grasp", "check": "grasp: closed on nothing", "to": "app"}]
    assert policy.exits[-1] == {"t": 15, "mode": "grasp", "guard": "closed"}
    # back in H_o with the fingers still closed: nothing counts until they have opened in this grasp
    again, _, _ = make(N_grasp=100, recovery=2, grasp_check="closed")
    step(again, fingers(obs(AT_OBJECT), 0.0005))
    for _ in range(3 * EMPTY_GRASP_STEPS):
        step(again, fingers(obs(low), 0.0005))
    assert again.mode == "grasp" and again.retries == []
    step(again, fingers(obs(low), 0.02))  # open (Sec. III-B's 0.02 m)
    for _ in range(EMPTY_GRASP_STEPS + 1):
        step(again, fingers(obs(low), 0.0005))
    assert again.mode == "app" and again.retries[0]["check"] == "grasp: closed on nothing"
    # no retry left: the budget rules
    step(policy, obs(AT_OBJECT))
    for _ in range(20):
        step(policy, fingers(obs(low), 0.0005))
    assert policy.mode == "grasp" and len(policy.retries) == 1
    # a hold on an object (fingers 15 mm from closed) never counts
    held, _, _ = make(N_grasp=100, recovery=1, grasp_check="closed")
    step(held, obs(AT_OBJECT))
    for _ in range(20):
        step(held, fingers(obs(low), 0.015))
    assert held.mode == "grasp" and held.retries == []


def test_a_re_approach_aims_at_retry_z_g_above_the_object():
    low = (0.0, 0.0, 0.04)
    policy, _, _ = make(N_grasp=2, recovery=1, retry_z_g=0.06)  # object center at z 0.02, z_g 0.10
    step(policy, obs(AT_OBJECT))  # app -> grasp at p^h_o = (0, 0, 0.12)
    assert policy.handoffs[-1]["target"] == pytest.approx([0.0, 0.0, 0.12])
    step(policy, obs(low))
    a = step(policy, obs(low))  # budget spent -> app: p^h_o now (0, 0, 0.08); error 0.04 m -> 0.8
    assert policy.mode == "app" and a[2] == pytest.approx(0.04 / 0.05)
    step(policy, obs(AT_OBJECT))  # the first handoff point is no longer in H_o
    assert policy.mode == "app"
    step(policy, obs((0.0, 0.0, 0.085)))
    assert policy.mode == "grasp" and policy.handoffs[-1]["target"] == pytest.approx([0.0, 0.0, 0.08])
    with pytest.raises(ValueError, match="retry_z_g must be None or a finite height > 0"):
        TransportConfig(retry_z_g=-0.01)


def test_the_closed_check_is_off_by_default_and_its_setting_is_checked():
    low = (0.0, 0.0, 0.04)
    for config in ({"recovery": 1}, {"grasp_check": "closed"}):  # budget check; no retries to spend
        policy, _, _ = make(N_grasp=30, **config)
        step(policy, obs(AT_OBJECT))
        for _ in range(20):
            step(policy, {**obs(low), GRIPPER_QPOS: np.array([0.0005, -0.0005])})
        assert policy.mode == "grasp" and policy.retries == [], config
    with pytest.raises(ValueError, match="grasp_check must be one of"):
        TransportConfig(grasp_check="early")
    policy, _, _ = make(recovery=1, grasp_check="closed")
    step(policy, obs(AT_OBJECT))
    o = obs((0.0, 0.0, 0.04))
    del o[GRIPPER_QPOS]
    with pytest.raises(KeyError, match="grasp_check .closed. needs"):
        policy.advance(o)


def test_a_dropped_object_in_transport_goes_back_to_approach_and_a_failed_place_back_to_transport():
    policy, _, place = make(N_place=1, recovery=2)
    step(policy, obs(AT_OBJECT))  # app -> grasp
    step(policy, obs(AT_OBJECT, LIFTED))  # lift -> trans
    step(policy, obs(AT_BASKET, LIFTED))  # in H_b -> place
    step(policy, obs(AT_BASKET, LIFTED))  # place budget (1) spent, object still lifted -> trans
    assert policy.retries[-1] == {"t": 3, "mode": "place", "check": "place: no success, object in hand",
                                  "to": "trans"}
    assert policy.mode == "place"  # trans's handoff guard fired at once: the place policy again
    assert len(place.prompts) == 2
    policy, _, _ = make(recovery=1)
    step(policy, obs(AT_OBJECT))  # app -> grasp
    step(policy, obs(AT_OBJECT, LIFTED))  # lift -> trans
    step(policy, obs(FAR, LIFTED))  # carrying
    step(policy, obs(FAR, RESTING))  # the object fell back to the floor: dropped -> app
    assert policy.mode == "app" and policy.retries[-1]["check"] == "transport: object dropped"
    assert policy.exits[-1]["guard"] == "dropped"


def _geometry(o, neighbour=None):
    """``o`` plus the boxes the clearance handoff reads: the 0.080 x 0.043 m box of
    tests/control/test_handoff.py at the object, fingers along world y (yaw 90 deg)."""
    from glovla.constants import EEF_QUAT, OBJECT_BOUNDS, OBSTACLES

    s = np.sin(np.pi / 4)
    c = o[OBJECT_CENTER]
    return {**o, EEF_QUAT: np.array([0.0, 0.0, s, s]),
            OBJECT_BOUNDS: np.array([c + [-0.04, -0.0215, -0.009], c + [0.04, 0.0215, 0.009]]),
            OBSTACLES: np.array([neighbour] if neighbour is not None else []).reshape(-1, 2, 3)}


def test_the_clearance_handoff_shifts_p_h_away_from_a_neighbour_and_records_it():
    near = [[0.015, -0.10, 0.0], [0.08, -0.074, 0.076]]
    policy, _, _ = make(handoff="clearance")
    a = step(policy, _geometry(obs(FAR), near))
    assert a[0] < 0  # aims at -x: p^h_o moved away from the neighbour at +x
    target = np.array([policy._shift[0], 0.0, 0.12])
    assert -0.03 <= target[0] <= -0.005 and policy._shift[1] == pytest.approx(0.0, abs=1e-12)
    step(policy, _geometry(obs(tuple(target)), near))  # in H_o at the shifted point -> grasp
    assert policy.mode == "grasp"
    assert policy.handoffs[0]["shift"] == pytest.approx([target[0], 0.0], abs=1e-12)
    assert policy.handoffs[0]["target"] == pytest.approx(target.tolist())
    # with nothing near, the clearance handoff is the fixed one
    free, _, _ = make(handoff="clearance")
    step(free, _geometry(obs(AT_OBJECT)))
    assert free.mode == "grasp" and free.handoffs[0]["shift"] == [0.0, 0.0]
    fixed, _, _ = make()
    step(fixed, obs(AT_OBJECT))
    assert "shift" not in fixed.handoffs[0]


def test_the_clearance_handoff_needs_the_boxes_and_the_setting_is_checked():
    policy, _, _ = make(handoff="clearance")
    with pytest.raises(KeyError, match="handoff 'clearance' needs obs"):
        step(policy, obs(FAR))
    with pytest.raises(ValueError, match="handoff must be one of"):
        TransportConfig(handoff="adaptive")


def test_the_release_place_height_is_set_by_the_object_in_hand_on_entry_into_transport():
    from glovla.constants import BASKET_BOUNDS, OBJECT_BOUNDS

    def carrying(eef, below):  # the object hangs ``below`` m under the hand; basket rim at z 0.10
        o = obs(eef, LIFTED)
        return {**o, OBJECT_BOUNDS: np.array([[-0.03, -0.03, eef[2] - below], [0.03, 0.03, eef[2]]]),
                BASKET_BOUNDS: np.array([[0.2, -0.1, 0.0], [0.4, 0.1, 0.10]])}

    policy, _, _ = make(place_height="release")
    step(policy, obs(AT_OBJECT))  # -> grasp
    step(policy, carrying((0.0, 0.0, 0.2), 0.18))  # lifted -> trans; z_p measured now
    # max(0.15, 0.10 + 0.05 + 0.18 - 0.05) = 0.28 above the basket center (0.05)
    a = step(policy, carrying((0.3, 0.0, 0.2), 0.18))
    assert a[2] == pytest.approx(1.0)  # up toward z 0.33, not down to 0.20
    step(policy, carrying((0.3, 0.0, 0.33), 0.18))
    assert policy.mode == "place"
    assert policy.handoffs[-1]["z_p"] == pytest.approx(0.28)
    assert policy.handoffs[-1]["target"] == pytest.approx([0.3, 0.0, 0.33])
    short, _, _ = make(place_height="release")  # a short object keeps the fixed z_p (0.15 here)
    step(short, obs(AT_OBJECT))
    step(short, carrying((0.0, 0.0, 0.2), 0.03))
    step(short, carrying(AT_BASKET, 0.03))
    assert short.mode == "place" and short.handoffs[-1]["z_p"] == pytest.approx(0.15)
    # from the centers alone (no boxes): resting center 0.02 on the floor (z 0), basket center 0.05
    # (rim 0.10); lifted to a center of 0.17 under a hand at 0.2: bottom 0.15, hanging 0.05 ...
    est, _, _ = make(place_height="release_estimated")
    step(est, obs(AT_OBJECT))
    step(est, obs((0.0, 0.0, 0.2), 0.17))
    assert est.mode == "trans"
    step(est, obs(AT_BASKET, 0.17))  # max(0.15, 0.10 + 0.05 + 0.05 - 0.05) = 0.15: the fixed z_p
    assert est.mode == "place" and est.handoffs[-1]["z_p"] == pytest.approx(0.15)
    est, _, _ = make(place_height="release_estimated")  # ... and a carton lifted to 0.08: hangs 0.14
    step(est, obs(AT_OBJECT))
    step(est, obs((0.0, 0.0, 0.2), LIFTED))
    step(est, obs((0.3, 0.0, 0.29), LIFTED))  # max(0.15, 0.10 + 0.05 + 0.14 - 0.05) = 0.24
    assert est.mode == "place" and est.handoffs[-1]["z_p"] == pytest.approx(0.24)
    assert not TransportConfig(place_height="release_estimated").reads_geometry
    with pytest.raises(KeyError, match="place_height 'release' needs obs"):
        p, _, _ = make(place_height="release")
        step(p, obs(AT_OBJECT))
        step(p, obs((0.0, 0.0, 0.2), LIFTED))


def test_local_policies_that_read_no_pixels_need_no_frame():
    policy, grasp, _ = make()
    grasp.reads_pixels = False  # read by the broker when the hybrid policy is built
    policy = HybridPolicy(grasp, FakePolicy(-0.5), TransportConfig(**SCENE_CONFIG), L_G, L_P)
    policy.reset(obs())
    policy.advance(obs(AT_OBJECT))
    assert policy.mode == "grasp" and not policy.needs_pixels()
    policy.act(obs(AT_OBJECT))
    assert grasp.prompts == [L_G]  # queried all the same
