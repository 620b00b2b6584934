"""The README's main job (`glovla demo`) end to end: with the shipped policies, and from scratch
(demos -> clips -> training -> evaluation -> report, the smoke test of the whole pipeline)."""

import json

import pytest

from glovla.cli import main


@pytest.mark.sim
def test_main_job_with_the_shipped_policies(capsys, tmp_path):
    """`glovla demo`: the shipped multi-task policies, clean + one challenge scene, table and report
    at the end (one task keeps it short; the table's rows are per task and scene)."""
    rc = main(["demo", "--tasks", "butter", "--episodes", "1", "--scenes", "clean", "illumination-1",
               "--workers", "1", "--out", str(tmp_path)])
    out = capsys.readouterr().out
    assert rc == 0, out
    assert "using the shipped small policies 'libero_object'" in out
    rows = {tuple(line.split()[:2]): line.split() for line in out.splitlines() if line.startswith("butter ")}
    assert set(rows) == {("butter", "clean"), ("butter", "illumination-1")}
    assert rows[("butter", "clean")][2:4] == ["1/1", "1/1"], rows  # both methods solve clean init 0
    recs = [json.loads(x) for x in (tmp_path / "eval" / "records.jsonl").read_text().splitlines()]
    assert len(recs) == 4 and all(r["error"] is None for r in recs)
    assert {r["suite"] for r in recs} == {"libero_object", "libero_challenge"}
    clean = {r["method"]: r for r in recs if r["scene"] is None}
    assert clean["glovla"]["policy_queries"] < clean["fullvla"]["policy_queries"]  # fewer queries, same success
    assert (tmp_path / "report" / "report.html").is_file()
    assert f"report: {tmp_path / 'report' / 'report.html'}" in out


@pytest.mark.sim
def test_main_job_from_scratch_end_to_end(capsys, tmp_path):
    """Smoke test of the whole pipeline: demos -> extraction -> training -> evaluation -> report."""
    # 3 training steps leave the policies untrained: their episodes would run the suite's 280 steps
    rc = main(["demo", "--from-scratch", "--tasks", "alphabet_soup", "--demos", "2", "--train-steps", "3",
               "--image-size", "32", "--max-steps", "40",
               "--episodes", "1", "--scenes", "clean", "--videos", "1", "--workers", "1", "--out", str(tmp_path)])
    out = capsys.readouterr().out
    assert rc == 0, out
    assert (tmp_path / "demos" / "alphabet_soup_demo.hdf5").is_file()
    assert (tmp_path / "clips" / "grasp_clips.hdf5").is_file()
    for role in ("full", "grasp", "place"):
        assert (tmp_path / "ckpt" / role / "model.safetensors").is_file()
    recs = [json.loads(x) for x in (tmp_path / "eval" / "records.jsonl").read_text().splitlines()]
    assert sorted(r["method"] for r in recs) == ["fullvla", "glovla"]
    assert all(r["error"] is None and (tmp_path / "eval" / r["video"]).is_file() for r in recs)
    assert all(r["steps"] <= 40 and r["policy_id"].endswith("|max_steps=40") for r in recs)
    page = (tmp_path / "report" / "report.html").read_text()
    assert page.count("data:image/gif;base64,") == 2  # the FullVLA | GloVLA pair
