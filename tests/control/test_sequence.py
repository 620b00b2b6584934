"""GloVLA on a two-object task: stages of the hybrid policy in sequence, on hand-made observations.

Scene: targets resting at (0, 0, 0.02) and (0.1, 0, 0.02), basket at (0.3, 0, 0.05); with the
offsets below p^h_o = c_o + (0, 0, 0.10) and p^h_b = c_b + (0, 0, 0.15)."""

import numpy as np
import pytest

from glovla.constants import (
    BASKET_CENTER,
    EEF_POS,
    GRIPPER_QPOS,
    OBJECT_CENTER,
    PLACED,
    PROMPT,
    TARGET_CENTERS,
)
from glovla.control import HybridPolicy, TransportConfig
from glovla.control.sequence import SequencedHybrid

TARGETS = ("alphabet_soup_1", "salad_dressing_1")
CONFIG = TransportConfig(z_g=0.10, z_p=0.15, N_grasp=80, N_place=60)


class FakePolicy:
    def __init__(self, marker):
        self.marker, self.prompts, self.resets = marker, [], 0

    def infer(self, obs):
        self.prompts.append((obs[PROMPT], obs[OBJECT_CENTER].tolist()))
        a = np.zeros((10, 7))
        a[:, 0] = self.marker
        return {"actions": a}

    def reset(self):
        self.resets += 1


def obs(eef, z=(0.02, 0.02), placed=(False, False)):
    return {EEF_POS: np.array(eef, float), OBJECT_CENTER: np.array([9.0, 9.0, 9.0]),  # not the stages'
            TARGET_CENTERS: np.array([[0.0, 0.0, z[0]], [0.1, 0.0, z[1]]]), PLACED: np.array(placed),
            BASKET_CENTER: np.array([0.3, 0.0, 0.05]), GRIPPER_QPOS: np.zeros(2), PROMPT: "put both ..."}


def make():
    grasp, place = FakePolicy(0.5), FakePolicy(-0.5)
    stages = [HybridPolicy(grasp, place, CONFIG, f"pick up the {o[:-2].replace('_', ' ')}", "place it in the basket")
              for o in TARGETS]
    seq = SequencedHybrid(stages, TARGETS)
    seq.reset(obs((0.0, 0.0, 0.5)))
    return seq, grasp, place


def step(seq, o):
    seq.advance(o)
    return seq.act(o)


def test_each_target_gets_its_own_approach_grasp_and_place_and_the_episode_ends_after_the_last():
    seq, grasp, place = make()
    a = step(seq, obs((0.0, 0.0, 0.5)))  # app toward target 1's handoff (0, 0, 0.12): straight down
    np.testing.assert_allclose(a[:3], [0, 0, -1])
    assert seq.target == TARGETS[0]
    step(seq, obs((0.0, 0.0, 0.12)))  # in H_o of target 1: grasp
    step(seq, obs((0.0, 0.0, 0.12), z=(0.08, 0.02)))  # lifted: trans
    step(seq, obs((0.3, 0.0, 0.20), z=(0.2, 0.02)))  # in H_b: place
    assert seq.mode == "place" and seq.target == TARGETS[0]
    # target 1 in the basket (its own predicate; the task's is not yet true): stage 2 starts in app
    a = step(seq, obs((0.3, 0.0, 0.20), z=(0.06, 0.02), placed=(True, False)))
    assert seq.target == TARGETS[1] and seq.mode == "app" and not seq.done
    np.testing.assert_allclose(a[:3], [-1, 0, -1])  # from (0.3, 0, 0.2) toward (0.1, 0, 0.12)
    assert a[6] == -1  # gripper open
    step(seq, obs((0.1, 0.0, 0.12), placed=(True, False)))
    step(seq, obs((0.1, 0.0, 0.12), z=(0.06, 0.08), placed=(True, False)))
    step(seq, obs((0.3, 0.0, 0.20), z=(0.06, 0.2), placed=(True, False)))
    seq.advance(obs((0.3, 0.0, 0.20), z=(0.06, 0.06), placed=(True, True)))
    assert seq.done
    # each grasp query saw its own target's center and instruction
    assert [p for p, _ in grasp.prompts] == ["pick up the alphabet soup", "pick up the salad dressing"]
    assert [c for _, c in grasp.prompts] == [[0.0, 0.0, 0.02], [0.1, 0.0, 0.02]]
    assert grasp.resets == 2 and place.resets == 2  # once per stage
    # the log: the stages joined on one time axis, each exit naming its object
    assert seq.mode_timeline == [(0, "app"), (1, "grasp"), (2, "trans"), (3, "place"), (4, "end"),
                                 (4, "app"), (5, "grasp"), (6, "trans"), (7, "place"), (8, "end")]
    assert [(e["object"], e["mode"], e["guard"]) for e in seq.exits][3:5] == [
        (TARGETS[0], "place", "success"), (TARGETS[1], "app", "handoff")]
    assert seq.steps_per_mode == {"app": 2, "grasp": 2, "trans": 2, "place": 2} and seq.queries == 4
    assert [h["object"] for h in seq.handoffs] == [TARGETS[0], TARGETS[0], TARGETS[1], TARGETS[1]]


def test_a_place_budget_spent_moves_on_to_the_next_target():
    stages = [HybridPolicy(FakePolicy(0.5), FakePolicy(-0.5), TransportConfig(N_app=1, N_grasp=1, N_trans=1, N_place=2),
                           "pick up the a", "place it in the basket") for _ in TARGETS]
    seq = SequencedHybrid(stages, TARGETS)
    seq.reset(obs((0.0, 0.0, 0.5)))
    for _ in range(5):  # nothing moves: every budget runs out
        step(seq, obs((0.0, 0.0, 0.5)))
    seq.advance(obs((0.0, 0.0, 0.5)))
    assert seq.target == TARGETS[1] and seq.mode == "app"
    assert seq.exits[3]["guard"] == "budget" and seq.exits[3]["mode"] == "place"


def test_a_multi_object_observation_without_its_keys_is_a_clear_error():
    seq, _, _ = make()
    o = obs((0.0, 0.0, 0.5))
    del o[TARGET_CENTERS]
    with pytest.raises(KeyError, match="target_centers"):
        seq.advance(o)
    with pytest.raises(ValueError, match="one stage per target"):
        SequencedHybrid([], TARGETS)
    with pytest.raises(RuntimeError, match="reset"):
        SequencedHybrid([make()[0].stages[0]], TARGETS[:1]).act(obs((0, 0, 0.5)))
