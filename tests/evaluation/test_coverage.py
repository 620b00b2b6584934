"""Eq. 12 before an evaluation: the shipped local policies cover the default handoffs, a raised
handoff does not, a remote policy cannot be checked, and --strict refuses before any work."""

import argparse
from pathlib import Path

import h5py
import pytest

from glovla.cli import main
from glovla.cli.evaluate import coverage_ok
from glovla.control.transport import TransportConfig
from glovla.datafile import extraction_of
from glovla.evaluation.coverage import check
from glovla.policies.factory import parse_spec

SHIPPED = Path(__file__).resolve().parents[2] / "src/glovla/assets/policies/libero_object"
LOCAL = parse_spec("glovla", f"ckpt:{SHIPPED}")


def test_shipped_local_policies_cover_the_default_handoffs():
    g, p = check(LOCAL, TransportConfig())
    cfg = TransportConfig()
    assert g.role == "grasp" and g.radius == 0.2 and g.covered is True
    assert g.bound == pytest.approx(cfg.epsilon + cfg.z_g)  # rho_o = 0, eta = 0
    assert p.role == "place" and p.radius == 0.3 and p.covered is True
    assert p.bound == pytest.approx(cfg.epsilon + cfg.z_p)
    assert "inside" in g.message() and "r_o = 0.200 m" in g.message()


def test_a_handoff_above_the_clip_radius_is_outside_and_eta_counts():
    g, _ = check(LOCAL, TransportConfig(z_g=0.25))
    assert g.covered is False and "OUTSIDE" in g.message()
    g, _ = check(LOCAL, TransportConfig(), eta=0.08)  # 0.01 + 0.08 + 0.12 > 0.2
    assert g.bound == pytest.approx(0.21) and g.covered is False
    with pytest.raises(ValueError, match="eta"):
        check(LOCAL, TransportConfig(), eta=-0.01)


def test_remote_policies_and_full_demo_checkpoints_are_not_checkable():
    g, p = check({"grasp": "openpi://127.0.0.1:8000", "place": f"ckpt:{SHIPPED / 'full'}"}, TransportConfig())
    assert g.covered is None and "openpi policy" in g.message()
    assert p.covered is None and "records no extraction radii" in p.message()


def test_extraction_of_reads_clip_files_and_refuses_mixed_or_full_demos(tmp_path):
    def clip_file(name, **attrs):
        path = tmp_path / name
        with h5py.File(path, "w") as f:
            d = f.create_group("data")
            for k, v in attrs.items():
                d.attrs[k] = v
        return path

    a = clip_file("a.hdf5", phase="grasp", r_o=0.2, r_b=0.3)
    b = clip_file("b.hdf5", phase="grasp", r_o=0.15, r_b=0.35)
    assert extraction_of([a, b]) == {"phase": "grasp", "r_o": 0.15, "r_b": 0.3}  # smallest radii
    assert extraction_of([a, clip_file("c.hdf5", phase="place", r_o=0.2, r_b=0.3)]) is None
    assert extraction_of([a, clip_file("demo.hdf5")]) is None


def _args(strict, eta=0.0):
    return argparse.Namespace(strict=strict, eta=eta)


def test_warn_by_default_refuse_with_strict(capsys):
    assert coverage_ok(_args(False), LOCAL, {"z_g": 0.25}) is True
    assert "warning: grasp" in capsys.readouterr().err
    assert coverage_ok(_args(True), LOCAL, {"z_g": 0.25}) is False
    assert "error: Eq. 12" in capsys.readouterr().err
    assert coverage_ok(_args(True), LOCAL, {}) is True
    assert capsys.readouterr().err == ""


def test_eval_strict_refuses_before_creating_anything(tmp_path, capsys):
    out = tmp_path / "ev"
    rc = main(["eval", "--method", "glovla", "--policy", f"ckpt:{SHIPPED}", "--tasks", "ketchup", "--runs", "1",
               "--episodes", "1", "--transport", "z_g=0.25", "--strict", "--out", str(out)])
    assert rc == 2
    assert "OUTSIDE" in capsys.readouterr().err
    assert not out.exists()
