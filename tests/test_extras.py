"""The inference thread scope: one torch thread for a small network's query, the process's count
restored after it."""

import numpy as np
import pytest

torch = pytest.importorskip("torch")

from glovla.extras import inference_threads  # noqa: E402


def test_inference_threads_scope_the_count_and_restore_it_even_on_an_error():
    torch.set_num_threads(2)
    with inference_threads():
        assert torch.get_num_threads() == 1
    assert torch.get_num_threads() == 2
    with pytest.raises(RuntimeError):
        with inference_threads(1):
            raise RuntimeError("boom")
    assert torch.get_num_threads() == 2


def test_a_policy_query_runs_on_one_thread_and_acts_as_on_two(monkeypatch):
    import importlib.util
    from pathlib import Path

    import glovla.policies.vla.policy as vla

    spec = importlib.util.spec_from_file_location(
        "shipped_actions", Path(__file__).resolve().parent / "policies/data/shipped_actions.py")
    data = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(data)
    probe_obs = data.probe_obs
    policy = vla.SmallVLAPolicy(data.SHIPPED / "full")
    seen = []
    forward = policy.model.forward
    monkeypatch.setattr(policy.model, "forward", lambda *a: (seen.append(torch.get_num_threads()), forward(*a))[1])
    torch.set_num_threads(2)
    one = policy.infer(probe_obs())["actions"]
    assert seen == [1] and torch.get_num_threads() == 2
    monkeypatch.setattr(vla, "inference_threads", lambda: inference_threads(2))
    two = policy.infer(probe_obs())["actions"]
    assert seen == [1, 2]
    np.testing.assert_array_equal(one, two)
