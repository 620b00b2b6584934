"""Which rendering profile ``glovla eval`` picks for a policy: LIBERO's reference look for policies
trained on LIBERO's own data (remote VLAs, LeRobot checkpoints), ours for our checkpoints."""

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
