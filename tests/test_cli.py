"""CLI: argument errors and the end-to-end smoke test of the README's main job."""

import json

import pytest

from glovla.cli import main


def test_tasks_json_lists_ten(capsys):
    assert main(["tasks", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert len(rows) == 10 and rows[0]["short_name"] == "alphabet_soup"


def test_unknown_task_exits_2_with_the_valid_names(capsys):
    assert main(["expert", "eval", "--tasks", "mustard"]) == 2
    err = capsys.readouterr().err
    assert "unknown task 'mustard'" in err and "orange_juice" in err


def test_episodes_out_of_range_exits_2(capsys):
    assert main(["expert", "eval", "--episodes", "51"]) == 2
    assert "--episodes must be in [1, 50]" in capsys.readouterr().err


def test_missing_demo_file_exits_2(capsys, tmp_path):
    assert main(["demos", "info", str(tmp_path / "none.hdf5")]) == 2
    assert "no such file" in capsys.readouterr().err


@pytest.mark.sim
def test_expert_eval_json(capsys):
    assert main(["expert", "eval", "--tasks", "tomato_sauce", "--episodes", "2", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["tasks"]["tomato_sauce"]["episodes"] == 2
    assert out["tasks"]["tomato_sauce"]["success_rate"] == 1.0


@pytest.mark.sim
def test_main_job_end_to_end(capsys, tmp_path):
    """Smoke test: `glovla demo` records demos, replays them without divergence, summarizes."""
    rc = main(["demo", "--num", "1", "--image-size", "32", "--out", str(tmp_path)])
    out = capsys.readouterr().out
    assert rc == 0, out
    assert "replay reproduces every demo" in out
    assert (tmp_path / "alphabet_soup_demo.hdf5").is_file()
    rc = main(["demos", "replay", str(tmp_path / "alphabet_soup_demo.hdf5"), "--json"])
    rep = json.loads(capsys.readouterr().out)
    assert rc == 0 and rep["all_ok"] and rep["demos"][0]["max_state_error"] == 0.0
