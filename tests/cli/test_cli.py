"""CLI: argument errors and the commands' contracts (the main job end to end: test_main_job.py)."""

import json

import pytest

from glovla.cli import main


def test_tasks_json_lists_the_ten_tasks_then_the_ten_pairs(capsys):
    assert main(["tasks", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert len(rows) == 20 and rows[0]["short_name"] == "alphabet_soup"
    assert [r["suite"] for r in rows] == ["libero_object"] * 10 + ["libero_object_pairs"] * 10
    assert rows[10]["objects"] == ["alphabet_soup_1", "salad_dressing_1"] and rows[10]["max_steps"] == 520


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
def test_bad_expert_override_exits_2_naming_the_fields(capsys, tmp_path):
    assert main(["demos", "generate", "--task", "butter", "--num", "1", "--out", str(tmp_path),
                 "--expert", "grasp_depth=0.1"]) == 2
    assert "max_grasp_depth_m" in capsys.readouterr().err
    assert main(["demos", "generate", "--task", "butter", "--num", "1", "--out", str(tmp_path),
                 "--expert", "max_grasp_depth_m=deep"]) == 2
    assert "'deep' is not a valid value" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


@pytest.mark.sim
def test_expert_eval_json(capsys):
    assert main(["expert", "eval", "--tasks", "tomato_sauce", "--episodes", "2", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["tasks"]["tomato_sauce"]["episodes"] == 2
    assert out["tasks"]["tomato_sauce"]["success_rate"] == 1.0


def test_main_job_refuses_tasks_its_policies_were_not_trained_on(capsys, tmp_path, monkeypatch):
    import glovla.mainjob

    monkeypatch.setitem(glovla.mainjob.SHIPPED, "soup_only", ("alphabet_soup",))
    rc = main(["demo", "--policies", "soup_only", "--tasks", "butter", "--out", str(tmp_path)])
    err = capsys.readouterr().err
    assert rc == 2
    assert "not trained on butter" in err and "alphabet_soup" in err
    monkeypatch.delitem(glovla.mainjob.SHIPPED, "soup_only")
    assert main(["demo", "--policies", "nope", "--out", str(tmp_path)]) == 2
    assert "valid: libero_object, libero_object_plain" in capsys.readouterr().err
    assert main(["demo", "--tasks", "soup", "--out", str(tmp_path)]) == 2
    assert not (tmp_path / "eval").exists()


def test_eval_rejects_empty_plans_before_any_work(capsys, tmp_path):
    for flag in (["--episodes", "0"], ["--runs", "-1"]):
        assert main(["eval", "--method", "glovla", "--policy", "oracle", "--tasks", "butter", *flag,
                     "--out", str(tmp_path / "ev")]) == 2
        assert "must be >= 1" in capsys.readouterr().err
    assert not (tmp_path / "ev").exists()


@pytest.mark.faults
def test_eval_exits_3_when_episodes_end_in_errors(capsys, tmp_path):
    """A policy that cannot be loaded makes every episode an error record: the command must say so
    in its exit status (a sweep script cannot read the table)."""
    import shutil

    from glovla.mainjob import shipped_policies

    bad = tmp_path / "bad"
    bad.mkdir()
    shutil.copy(shipped_policies() / "full" / "config.json", bad / "config.json")
    (bad / "model.safetensors").write_bytes(b"not a safetensors file")
    rc = main(["eval", "--method", "fullvla", "--policy", f"ckpt:{bad}", "--tasks", "butter", "--runs", "1",
               "--episodes", "2", "--out", str(tmp_path / "ev"), "--json"])
    assert rc == 3
    recs = [json.loads(x) for x in (tmp_path / "ev" / "records.jsonl").read_text().splitlines()]
    assert len(recs) == 2 and all(r["error"] for r in recs)


def test_outputs_are_checked_before_any_work(tmp_path, capsys):
    afile = tmp_path / "afile"
    afile.write_text("")
    cases = [
        (["eval", "--method", "glovla", "--policy", "oracle", "--out", str(afile)], "exists and is not a directory"),
        (["report", str(tmp_path), "--out", str(afile)], "exists and is not a directory"),
        (["challenge", "render", "--task", "ketchup", "--scene", "clutter-1", "--out", str(tmp_path)],
         "is a directory"),
        (["challenge", "render", "--task", "ketchup", "--scene", "clutter-1", "--out", str(tmp_path / "no/x.png")],
         "does not exist"),
        (["rollout", "--method", "glovla", "--policy", "oracle", "--task", "ketchup", "--video", str(tmp_path)],
         "is a directory"),
    ]
    for argv, match in cases:
        assert main(argv) == 2, argv
        assert match in capsys.readouterr().err, argv
    assert sorted(p.name for p in tmp_path.iterdir()) == ["afile"]  # nothing created


def _unshare_ro_available() -> bool:
    import shutil
    import subprocess

    if shutil.which("unshare") is None:
        return False
    # the whole recipe the test needs: a private mount namespace, a tmpfs, remounted read-only
    probe = ("d=$(mktemp -d); mount -t tmpfs -o size=1m tmpfs $d && mount -o remount,ro $d && umount $d; "
             "rc=$?; rmdir $d; exit $rc")
    r = subprocess.run(["unshare", "-m", "sh", "-c", probe], capture_output=True)
    return r.returncode == 0


@pytest.mark.faults
@pytest.mark.skipif(not _unshare_ro_available(), reason="needs `unshare -m` (root) for a read-only mount")
def test_a_read_only_output_location_is_a_clear_error(tmp_path):
    import subprocess
    import sys

    ro = tmp_path / "ro"
    ro.mkdir()
    script = (f"mount -t tmpfs -o size=1m tmpfs {ro} && mount -o remount,ro {ro} && "
              f"exec {sys.executable} -m glovla.cli eval --method glovla --policy oracle --tasks ketchup "
              f"--runs 1 --episodes 1 --out {ro}/ev")
    r = subprocess.run(["unshare", "-m", "sh", "-c", script], capture_output=True, text=True, timeout=120)
    assert r.returncode == 2, r.stderr[-2000:]
    assert "not writable (read-only file system" in r.stderr and "Traceback" not in r.stderr


@pytest.mark.parametrize("argv, message", [
    (["eval", "--method", "glovla", "--policy", "oracle", "--workers", "0"], "--workers 0: must be >= 1"),
    (["demos", "generate", "--task", "ketchup", "--num", "2", "--image-size", "0"],
     "--image-size 0: must be in [16, 1024]"),
    (["demo", "--workers", "0"], "--workers 0: must be >= 1"),
    (["demo", "--max-steps", "0"], "--max-steps 0: must be >= 1"),
    (["eval", "--method", "glovla", "--policy", "oracle", "--max-steps", "-3"], "--max-steps -3: must be >= 1"),
    (["challenge", "feasibility", "--workers", "0"], "--workers 0: must be >= 1"),
    (["rollout", "--method", "glovla", "--policy", "oracle", "--task", "ketchup", "--init", "-1"],
     "--init -1: must be >= 0"),
    (["train", "--data", "x.hdf5", "--steps", "0"], "--steps 0: must be >= 1"),
])
def test_numbers_out_of_range_are_refused_before_any_directory_is_made(argv, message, tmp_path, capsys):
    out = tmp_path / "out"
    assert main(argv + ([] if argv[0] == "rollout" else ["--out", str(out)])) == 2
    assert message in capsys.readouterr().err
    assert not out.exists()


def test_main_job_with_an_unknown_scene_or_task_leaves_nothing(tmp_path, capsys):
    for flag in (["--scenes", "nosuch"], ["--tasks", "nosuch"]):
        assert main(["demo", *flag, "--out", str(tmp_path / "d")]) == 2
        assert "nosuch" in capsys.readouterr().err
    assert not (tmp_path / "d").exists()


def test_user_errors_are_one_line_and_debug_shows_the_traceback(capsys, monkeypatch):
    from glovla.errors import UnknownNameError, UserError

    assert main(["expert", "eval", "--tasks", "mustard"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("glovla: error: unknown task 'mustard'") and "Traceback" not in err
    with pytest.raises(UnknownNameError, match="unknown task 'mustard'") as info:
        main(["--debug", "expert", "eval", "--tasks", "mustard"])
    assert isinstance(info.value, UserError) and isinstance(info.value, KeyError)  # both, for Python callers


def test_a_bug_keeps_its_traceback(monkeypatch):
    """Not a user mistake: an internal error escapes the CLI as it is, not as 'glovla: error:'."""
    import glovla.cli.tasks

    def broken(args):
        raise RuntimeError("internal bug")

    monkeypatch.setattr(glovla.cli.tasks, "cmd_tasks", broken)
    with pytest.raises(RuntimeError, match="internal bug"):
        main(["tasks"])


@pytest.mark.faults
@pytest.mark.skipif(not __import__("os").path.isdir("/proc/self"), reason="needs Linux's /proc")
@pytest.mark.parametrize("argv, flag", [
    (["challenge", "render", "--task", "butter", "--scene", "clean", "--out", "/proc/x.png"], "--out /proc/x.png"),
    (["rollout", "--method", "glovla", "--policy", "oracle", "--task", "butter", "--video", "/proc/x.gif"],
     "--video /proc/x.gif"),
])
def test_an_output_on_a_file_system_that_takes_no_files_is_refused_before_the_work(argv, flag, capsys):
    """/proc passes os.access as root but takes no new files: refused up front, not after the
    episode or the render (whose result would be lost), and not called a full disk."""
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert f"{flag}: cannot create files in /proc" in err and "no space" not in err


@pytest.mark.faults
@pytest.mark.parametrize("command", [["demos", "info"], ["demos", "replay"], ["extract", "--demos"],
                                     ["train", "--data"]])
def test_a_demo_without_actions_is_named_by_every_command(command, tmp_path, capsys):
    import h5py
    import numpy as np

    path = tmp_path / "noact.hdf5"
    with h5py.File(path, "w") as f:
        g = f.create_group("data")
        g.attrs["task"] = "milk"
        demo = g.create_group("demo_0")
        demo.create_dataset("states", data=np.zeros((5, 10)))
    out = [] if command[0] == "demos" else ["--out", str(tmp_path / "out")]
    assert main([*command, str(path), *out]) == 2
    assert f"{path}: demo_0/actions: missing key" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()
