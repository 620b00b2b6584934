"""Which rendering profile ``glovla eval`` picks for a policy: LIBERO's reference look for policies
trained on LIBERO's own data (remote VLAs, LeRobot checkpoints), ours for our checkpoints."""

from pathlib import Path

from glovla.cli.evaluate import render_profile_for


def test_remote_policies_get_the_upstream_profile_and_ours_the_default(capsys):
    assert render_profile_for("fullvla", "openpi://127.0.0.1:8000", None) == "upstream"
    assert "profile 'upstream' for the openpi policy" in capsys.readouterr().err
    assert render_profile_for("glovla", "grasp=ckpt:runs/g,place=gr00t://127.0.0.1:5555", None) == "upstream"
    assert "for the gr00t policy" in capsys.readouterr().err
    assert render_profile_for("fullvla", "lerobot:/models/act", None, quiet=True) == "upstream"
    assert capsys.readouterr().err == ""
    assert render_profile_for("fullvla", "ckpt:runs/full", None) == "faithful"
    assert render_profile_for("glovla", "oracle", None) == "faithful"
    assert render_profile_for("fullvla", "openpi://127.0.0.1:8000", "faithful") == "faithful"  # asked for


def test_the_asset_cache_setting_reaches_every_episode_job(tmp_path, monkeypatch):
    """``--asset-cache-mb`` goes into each job (the worker's SimConfig reads it there); without it
    the jobs carry nothing and the workers keep MuJoCo's default. ``--adopt-weights`` reaches the
    evaluation."""
    from glovla.cli import main
    from glovla.evaluation import protocol

    seen, adopt = [], []

    def fake_evaluate(jobs, out, **kw):
        seen.append([j.get("asset_cache_mb", "absent") for j in jobs])
        adopt.append(kw["adopt_weights"])
        Path(out).mkdir(parents=True)
        return []

    monkeypatch.setattr(protocol, "evaluate", fake_evaluate)
    monkeypatch.setattr(protocol, "summarize", lambda records: {"rows": []})
    args = ["eval", "--method", "fullvla", "--policy", "expert", "--tasks", "butter", "--runs", "1",
            "--episodes", "2", "--json"]
    assert main(args + ["--out", str(tmp_path / "a"), "--asset-cache-mb", "0"]) == 0
    assert main(args + ["--out", str(tmp_path / "b")]) == 0
    assert main(args + ["--out", str(tmp_path / "c"), "--adopt-weights"]) == 0
    assert seen == [[0, 0], ["absent", "absent"], ["absent", "absent"]]
    assert adopt == [False, False, True]  # --adopt-weights reaches the evaluation, off unless given
