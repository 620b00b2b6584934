"""`glovla challenge ...` and `glovla eval --suite libero_challenge`: output, errors, resume."""

import json

import numpy as np
import pytest

from glovla.cli import main


def test_list_json_has_fifty_scenes_and_the_levels(capsys):
    assert main(["challenge", "list", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert len(out["scenes"]) == 50
    assert out["levels"]["clutter"]["3"] == {"count": 4}


def test_list_filters_and_prints_counts(capsys):
    assert main(["challenge", "list", "--scenes", "hard"]) == 0
    out = capsys.readouterr().out
    assert "hard-07" in out and "clutter-1" not in out
    assert "10 scenes: 0 easy, 0 medium, 10 hard" in out


def test_unknown_scene_exits_2_listing_valid_ones(capsys):
    assert main(["challenge", "list", "--scenes", "fog-1"]) == 2
    err = capsys.readouterr().err
    assert "unknown scene 'fog-1'" in err and "hard-07" in err


def test_eval_rejects_scenes_on_the_clean_suite(capsys, tmp_path):
    assert main(["eval", "--method", "glovla", "--policy", "oracle", "--scenes", "clutter-1",
                 "--out", str(tmp_path)]) == 2
    assert "--scenes needs --suite libero_challenge" in capsys.readouterr().err


@pytest.mark.sim
def test_feasibility_table_and_resume(capsys, tmp_path):
    args = ["challenge", "feasibility", "--scenes", "illumination-1", "--tasks", "butter", "--episodes", "2",
            "--out", str(tmp_path), "--json"]
    assert main(args) == 0
    tab = json.loads(capsys.readouterr().out)
    (pair,) = tab["pairs"]
    assert pair["scene"] == "illumination-1" and pair["episodes"] == 2 and pair["successes"] == 2
    lines = (tmp_path / "feasibility.jsonl").read_text().splitlines()
    assert len(lines) == 2
    assert main(args) == 0  # resumed: nothing rerun, nothing duplicated
    capsys.readouterr()
    assert (tmp_path / "feasibility.jsonl").read_text().splitlines() == lines
    assert json.loads((tmp_path / "feasibility.json").read_text())["summary"]["feasible_pairs"] == 1


@pytest.mark.sim
def test_render_one_scene_and_a_sheet(capsys, tmp_path):
    from PIL import Image

    one = tmp_path / "one.png"
    assert main(["challenge", "render", "--scene", "illumination-6", "--task", "milk", "--out", str(one),
                 "--image-size", "64"]) == 0
    img = np.asarray(Image.open(one))
    assert img.shape == (64 + 16, 128, 3)
    sheet = tmp_path / "sheet.png"
    assert main(["challenge", "render", "--task", "milk", "--scenes", "clean", "illumination-6", "visual-shift-1",
                 "--out", str(sheet), "--image-size", "64"]) == 0
    s = np.asarray(Image.open(sheet))
    assert s.shape == (64 + 16 + 4, 5 * (128 + 4), 3)
    cells = [s[16:80, k * 132:k * 132 + 64].astype(float) for k in range(3)]
    assert np.abs(cells[1] - cells[0]).mean() > 10  # the bright scene differs from the clean one
    assert np.all(s[:, 3 * 132:] == 255)  # empty cells stay blank


@pytest.mark.sim
def test_eval_on_a_challenge_scene_records_the_suite(capsys, tmp_path):
    assert main(["eval", "--suite", "libero_challenge", "--scenes", "clutter-1", "--method", "glovla",
                 "--policy", "oracle", "--tasks", "butter", "--runs", "1", "--episodes", "1",
                 "--out", str(tmp_path), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    (row,) = out["rows"]
    assert row["scene"] == "clutter-1" and row["episodes"] == 1
    (rec,) = [json.loads(x) for x in (tmp_path / "records.jsonl").read_text().splitlines()]
    assert rec["suite"] == "libero_challenge" and rec["scene"] == "clutter-1" and rec["error"] is None


@pytest.mark.sim
def test_both_methods_in_one_eval_share_the_scene_and_record_each(capsys, tmp_path):
    assert main(["eval", "--suite", "libero_challenge", "--scenes", "clutter-1", "--method", "glovla", "fullvla",
                 "--policy", "oracle", "expert", "--tasks", "butter", "--runs", "1", "--episodes", "2",
                 "--workers", "2", "--out", str(tmp_path), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert sorted((r["method"], r["episodes"]) for r in out["rows"]) == [("fullvla", 2), ("glovla", 2)]
    recs = [json.loads(x) for x in (tmp_path / "records.jsonl").read_text().splitlines()]
    assert sorted((r["method"], r["init_index"]) for r in recs) == [("fullvla", 0), ("fullvla", 1),
                                                                    ("glovla", 0), ("glovla", 1)]
    assert all(r["success"] for r in recs)  # privileged policies on an easy scene


def test_methods_and_policies_must_pair_up(capsys, tmp_path):
    assert main(["eval", "--method", "glovla", "fullvla", "--policy", "oracle", "--out", str(tmp_path)]) == 2
    assert "pair up" in capsys.readouterr().err
