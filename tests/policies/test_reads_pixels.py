"""Which policies the runner renders frames for: the privileged ones read state, the rest pixels."""

import numpy as np

from glovla.evaluation.corruptions import CorruptedView
from glovla.expert import ScriptedExpert
from glovla.policies.base import BasePolicy, reads_pixels
from glovla.policies.oracle import OracleLocalPolicy
from glovla.policies.wrappers import TimedPolicy


class _Zero(BasePolicy):
    def infer(self, obs):
        return {"actions": np.zeros((1, 7))}


def test_learned_like_policies_read_pixels_and_privileged_ones_do_not():
    assert reads_pixels(_Zero()) and reads_pixels(object())
    assert not reads_pixels(ScriptedExpert(sim=None))
    assert reads_pixels(ScriptedExpert(sim=None, reads_pixels=True))
    assert not reads_pixels(OracleLocalPolicy(None, "grasp"))
    assert reads_pixels(OracleLocalPolicy(None, "place", reads_pixels=True))


def test_wrappers_say_what_the_wrapped_policy_reads():
    expert = ScriptedExpert(sim=None)
    assert not reads_pixels(TimedPolicy(expert)) and reads_pixels(TimedPolicy(_Zero()))
    assert not reads_pixels(CorruptedView(expert, "blur")) and reads_pixels(CorruptedView(_Zero(), "blur"))


def test_the_privileged_specs_make_policies_that_read_no_pixels():
    from glovla.policies.factory import make_policies

    assert [reads_pixels(p) for p in make_policies("glovla", "oracle", sim=None).values()] == [False, False]
    assert [reads_pixels(p) for p in make_policies("fullvla", "expert", sim=None).values()] == [False]
