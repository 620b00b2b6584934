"""ChunkBroker: the first n_act actions of each chunk, a query only when they run out, the prompt
replaced, bad chunks refused."""

import numpy as np
import pytest

from glovla.constants import PROMPT
from glovla.control.chunking import ChunkBroker
from glovla.policies.base import BasePolicy


class _Counting(BasePolicy):
    """Chunk k is H actions whose first entry is k + i / 100 (i = index in the chunk)."""

    def __init__(self, horizon=5, bad=False):
        self.horizon, self.bad, self.prompts, self.resets = horizon, bad, [], 0

    def reset(self):
        self.resets += 1

    def infer(self, obs):
        self.prompts.append(obs[PROMPT])
        k = len(self.prompts) - 1
        a = np.zeros((self.horizon, 7))
        a[:, 0] = [min(1.0, k / 10 + i / 100) for i in range(self.horizon)]
        if self.bad:
            a[0, 0] = np.nan
        return {"actions": a}


def test_executes_the_first_n_act_then_queries_again():
    p = _Counting(horizon=5)
    b = ChunkBroker(p, n_act=3)
    got = [b.next({PROMPT: "original"}, "pick up the ketchup") for _ in range(7)]
    firsts = [round(float(a[0]), 2) for a, _ in got]
    assert firsts == [0.0, 0.01, 0.02, 0.1, 0.11, 0.12, 0.2]
    assert [q for _, q in got] == [True, False, False, True, False, False, True]
    assert p.prompts == ["pick up the ketchup"] * 3


def test_a_chunk_shorter_than_n_act_is_used_whole():
    b = ChunkBroker(_Counting(horizon=2), n_act=8)
    assert [b.next({}, "x")[1] for _ in range(4)] == [True, False, True, False]


def test_clear_and_reset_force_a_query_and_reset_resets_the_policy():
    p = _Counting()
    b = ChunkBroker(p, n_act=4)
    assert b.empty
    b.next({}, "x")
    assert not b.empty
    b.clear()
    assert b.empty and b.next({}, "x")[1]
    b.reset()
    assert b.empty and p.resets == 1


def test_bad_input_is_refused():
    with pytest.raises(TypeError, match="grasp policy must implement"):
        ChunkBroker(object(), 4, who="grasp policy")
    for n in (0, -1, 2.0, True):
        with pytest.raises(ValueError, match="n_act"):
            ChunkBroker(_Counting(), n)
    with pytest.raises(ValueError, match="non-finite|finite"):
        ChunkBroker(_Counting(bad=True), 4, who="place policy").next({}, "x")


def test_both_controllers_implement_the_controller_protocol():
    from glovla.control import HybridPolicy, TransportConfig
    from glovla.control.base import Controller
    from glovla.control.fullvla import FullVLAController
    from glovla.evaluation.episode import CONTROLLERS, build_controller
    from glovla.sim import get_task

    p = _Counting()
    obs = {"object_center": [0.0, 0.0, 0.0], "basket_center": [0.3, 0.0, 0.0], "eef_pos": [0.0, 0.0, 0.3]}
    for c in (HybridPolicy(p, p, TransportConfig(), "pick", "place"), FullVLAController(p, "do it")):
        c.reset(obs)
        assert isinstance(c, Controller)
    assert sorted(CONTROLLERS) == ["fullvla", "glovla"]
    assert isinstance(build_controller("fullvla", get_task("ketchup"), {"full": p}, TransportConfig()),
                      FullVLAController)
    with pytest.raises(ValueError, match="needs policies"):
        build_controller("glovla", get_task("ketchup"), {"grasp": p}, TransportConfig())
    with pytest.raises(ValueError, match="unknown method"):
        build_controller("other", get_task("ketchup"), {}, TransportConfig())


def test_a_policy_that_reads_no_pixels_is_queried_without_them():
    class _StateOnly(_Counting):
        reads_pixels = False

    b, plain = ChunkBroker(_StateOnly(horizon=2), n_act=2), ChunkBroker(_Counting(horizon=2), n_act=2)
    assert b.empty and not b.needs_pixels  # a query is due, but not of images
    assert plain.empty and plain.needs_pixels
    plain.next({PROMPT: "x"}, "y")
    assert not plain.needs_pixels  # one action queued: no query, no frame

    class _NoAttribute:  # the bare protocol: reads pixels unless it says otherwise
        def infer(self, obs):
            return {"actions": np.zeros((1, 7))}

        def reset(self):
            pass

    assert ChunkBroker(_NoAttribute(), n_act=1).needs_pixels
