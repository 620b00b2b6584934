"""`glovla study` end to end on tiny plans: records, the study's report section, resumption."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import pytest

from glovla.cli import main

pytestmark = pytest.mark.sim


def _records(path) -> list[dict]:
    return [json.loads(x) for x in path.read_text().splitlines() if x.strip()]


def test_a_tiny_offsets_study_reports_its_cells_and_reruns_nothing(tmp_path, capsys):
    argv = ["study", "offsets", "--policy", "oracle", "--params", "z_g", "--levels", "0", "16",
            "--conditions", "clean", "--episodes", "1", "--out", str(tmp_path)]
    assert main(argv) == 0
    out = capsys.readouterr().out
    recs = _records(tmp_path / "eval" / "records.jsonl")
    assert len(recs) == 2 and {r["policy_id"] for r in recs} == {"oracle", "oracle|z_g=0.2"}
    tables = json.loads((tmp_path / "report" / "tables.json").read_text())
    rows = {r[0]: r for r in tables["study_offsets_z_g"]["rows"]}
    assert set(rows) == {"base", "+16 λ"} and rows["+16 λ"][1] == "0.200"
    assert rows["base"][3].endswith("(1)") and rows["+16 λ"][3].endswith("(1)")  # one episode each
    assert "Handoff offset z_g" in out
    assert (tmp_path / "report" / "plots" / "study_offsets.png").stat().st_size > 1000
    assert "Handoff offset z_g" in (tmp_path / "report" / "report.html").read_text()
    assert main(argv) == 0  # a rerun finds every episode recorded
    assert len(_records(tmp_path / "eval" / "records.jsonl")) == 2


@pytest.mark.faults
def test_a_tiny_data_efficiency_study_survives_kill_9(tmp_path):
    """Killed while recording its demos; the same command again finishes the plan: demos, subset,
    clips, three trained policies, both methods' episodes, the table."""
    out = tmp_path / "study"
    cmd = [sys.executable, "-m", "glovla.cli", "study", "data-efficiency", "--task", "ketchup", "--num-demos", "2",
           "--demo-counts", "2", "--train-steps", "3", "--image-size", "32", "--conditions", "clean",
           "--episodes", "1", "--out", str(out), "--json"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    deadline = time.time() + 600
    while proc.poll() is None and time.time() < deadline and not list(out.glob("demos/*/.shards-*/k*.json")):
        time.sleep(0.05)
    assert proc.poll() is None, "finished before it could be killed"
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=1200)
    assert r.returncode == 0, r.stderr[-3000:]
    res = json.loads(r.stdout)
    assert res["episodes"] == 2 and res["errors"] == 0
    rows = res["tables"]["study_data_efficiency"]["rows"]
    assert [row[:2] for row in rows] == [["2", "FullVLA"], ["2", "GloVLA"], ["2", "GloVLA - FullVLA"]]
    assert rows[0][2].endswith("(1)") and rows[1][2].endswith("(1)")
    recs = _records(out / "eval" / "records.jsonl")
    assert sorted(x["method"] for x in recs) == ["fullvla", "glovla"]
    assert (out / "report" / "plots" / "study_data_efficiency.png").stat().st_size > 1000
    left = [str(p.relative_to(out)) for p in out.rglob("*") if p.name.endswith(".tmp") or ".shards-" in str(p)]
    assert left == []


def test_a_tiny_localization_study_records_errors_per_sigma(tmp_path, capsys):
    argv = ["study", "localization", "--policy", "oracle", "--sigmas", "0", "8", "--task", "milk",
            "--conditions", "clean", "--episodes", "1", "--out", str(tmp_path)]
    assert main(argv) == 0
    recs = _records(tmp_path / "eval" / "records.jsonl")
    assert {r["policy_id"] for r in recs} == {"oracle|localizer=noisy:0", "oracle|localizer=noisy:8"}
    big = next(r for r in recs if r["localizer"] == "noisy:8")
    assert all(h["localization_error"] > 0 for h in big["handoffs"])
    rows = json.loads((tmp_path / "report" / "tables.json").read_text())["study_localization"]["rows"]
    assert [r[0] for r in rows] == ["0", "8"] and [r[1] for r in rows] == ["1", "1"]
    assert rows[0][3] == "0.0 / 0.0"  # sigma 0: no error
    assert rows[1][6] == "-"  # the oracle policies have no clip radii: no Eq. 12 prediction
    assert (tmp_path / "report" / "plots" / "study_localization.png").stat().st_size > 1000
