"""Demo generation survives a crash: finished episodes are reused, the file equals an uninterrupted run's.

The expert is replaced by a fake episode function (deterministic in ``k``: every third episode
fails), so these tests need no simulator.
"""

import h5py
import numpy as np
import pytest

import glovla.expert.rollout as rollout
from glovla.expert.rollout import _next_batch, generate_demos


class FakeEpisodes:
    """Stands in for ``demo_job``: episode k "succeeds" unless k % 3 == 1; records which k ran."""

    def __init__(self, crash_at: int | None = None):
        self.ran: list[int] = []
        self.crash_at = crash_at

    def __call__(self, job: dict) -> dict:
        k = job["k"]
        if k == self.crash_at:
            raise KeyboardInterrupt  # the process dies here: nothing after this runs
        self.ran.append(k)
        success = k % 3 != 1
        if success:
            with h5py.File(job["shard"], "w") as f:
                g = f.create_group("data/demo_0")
                g.attrs["num_samples"] = 4
                g.create_dataset("actions", data=np.full((4, 7), float(job["seed"] % 1000)))
        return {"k": k, "task": job["task"], "init_index": job["init_index"], "seed": job["seed"],
                "success": success, "steps": 4}


def _actions(path) -> list[np.ndarray]:
    with h5py.File(path, "r") as f:
        return [f[f"data/demo_{i}/actions"][()] for i in range(len(f["data"]))]


def _generate(out, fake, monkeypatch, **kw):
    monkeypatch.setattr(rollout, "demo_job", fake)
    return generate_demos("cream_cheese", 6, out, image_size=16, seed=kw.pop("seed", 0), progress=False, **kw)


def test_next_batch_fills_holes_in_k_order():
    ok, bad = {"success": True}, {"success": False}
    assert _next_batch({}, 3, 6) == [0, 1, 2]
    assert _next_batch({0: ok, 1: bad, 2: ok}, 3, 6) == [3]  # one failure -> one more episode
    assert _next_batch({0: ok, 2: ok, 3: ok}, 3, 6) == [1]  # a hole below finished episodes comes first
    assert _next_batch({0: ok, 1: ok, 2: ok}, 3, 6) == []
    assert _next_batch({k: bad for k in range(6)}, 3, 6) == []  # attempts exhausted


def test_an_interrupted_run_resumes_and_writes_the_uninterrupted_file(tmp_path, monkeypatch):
    whole = FakeEpisodes()
    ref, _ = _generate(tmp_path / "ref", whole, monkeypatch)
    assert whole.ran == [0, 1, 2, 3, 4, 5, 6, 7, 8]  # 6 successes need 9 episodes (1, 4, 7 fail)

    crashed = FakeEpisodes(crash_at=5)
    with pytest.raises(KeyboardInterrupt):
        _generate(tmp_path / "run", crashed, monkeypatch)
    assert crashed.ran == [0, 1, 2, 3, 4]
    assert not (tmp_path / "run" / "cream_cheese_demo.hdf5").exists()

    resumed = FakeEpisodes()
    path, results = _generate(tmp_path / "run", resumed, monkeypatch)
    assert resumed.ran == [5, 6, 7, 8]  # nothing that finished runs again
    assert [r["k"] for r in results] == list(range(9))
    got, want = _actions(path), _actions(ref)
    assert len(got) == len(want) == 6
    for a, b in zip(got, want):
        np.testing.assert_array_equal(a, b)
    assert not list((tmp_path / "run").glob(".shards-*"))  # shards go once the file is written


def test_other_settings_do_not_reuse_the_shards(tmp_path, monkeypatch):
    crashed = FakeEpisodes(crash_at=3)
    with pytest.raises(KeyboardInterrupt):
        _generate(tmp_path, crashed, monkeypatch)
    other_seed = FakeEpisodes()
    _generate(tmp_path, other_seed, monkeypatch, seed=1)
    assert other_seed.ran[:3] == [0, 1, 2]  # a different seed makes different episodes: run again
    same = FakeEpisodes()
    _generate(tmp_path, same, monkeypatch)
    assert same.ran[0] == 3  # the seed-0 shards of the crashed run are still there and reused


def test_a_result_without_its_shard_runs_again(tmp_path, monkeypatch):
    crashed = FakeEpisodes(crash_at=3)
    with pytest.raises(KeyboardInterrupt):
        _generate(tmp_path, crashed, monkeypatch)
    (shard_dir,) = tmp_path.glob(".shards-*")
    (shard_dir / "k00002.hdf5").unlink()  # a success whose shard is gone is not finished
    (shard_dir / "k00000.json").write_text("{not json")  # nor is an unreadable result
    again = FakeEpisodes()
    _generate(tmp_path, again, monkeypatch)
    assert again.ran[:3] == [0, 2, 3]
