"""The extraction tool on real demo files: ours (centers stored) and official-layout (states only)."""

import json

import h5py
import numpy as np
import pytest

from glovla.cli import main
from glovla.datafile import DemoFileError
from glovla.expert.rollout import generate_demos
from glovla.extraction.dataset import extract
from glovla.extraction.rules import ExtractionConfig

pytestmark = pytest.mark.sim


@pytest.fixture(scope="module")
def demos(tmp_path_factory):
    out = tmp_path_factory.mktemp("xdemos")
    path, _ = generate_demos("chocolate_pudding", 2, out, image_size=32, seed=5, progress=False)
    return path


def _official_copy(src, dst):
    """A copy in the official LIBERO layout: no centers, no ee_pos; LIBERO's attributes."""
    with h5py.File(src, "r") as f, h5py.File(dst, "w") as g:
        data = g.create_group("data")
        data.attrs["problem_info"] = json.dumps(
            {"language_instruction": "pick up the chocolate pudding and place it in the basket"})
        for name in ("demo_0", "demo_1"):
            d = data.create_group(name)
            for key in ("actions", "states", "rewards", "dones"):
                f.copy(f[f"data/{name}/{key}"], d)
            o = d.create_group("obs")
            f.copy(f[f"data/{name}/obs/agentview_rgb"], o)


def test_clips_follow_the_manifest_and_carry_phase_instructions(demos, tmp_path, sim):
    m = extract([demos], tmp_path / "clips", sim=sim, progress=False)
    s = m["summary"]
    assert s["demos"] == 2 and s["retained"] == 2 and s["retained_fraction"] == 1.0
    with h5py.File(tmp_path / "clips" / "grasp_clips.hdf5", "r") as fg, h5py.File(demos, "r") as src:
        for row in m["demos"]:
            g = fg["data"][row["grasp_clip"]]
            assert g.attrs["instruction"] == "pick up the chocolate pudding"
            assert g.attrs["init_index"] == src[f"data/{row['demo']}"].attrs["init_index"]  # for --hold-out-inits
            assert g.attrs["t0"] == row["t_g0"] and g.attrs["t1"] == row["t_g1"]
            np.testing.assert_array_equal(g["actions"][()], src[f"data/{row['demo']}/actions"][row["t_g0"]:row["t_g1"]])
            assert g["obs/agentview_rgb"].shape[0] == row["grasp_len"] == row["t_g1"] - row["t_g0"]
            # the grasp clip starts open and contains the close command (Eqs. 3-4)
            assert g["actions"][0, 6] < 0 and (g["actions"][:, 6] > 0).any()
    with h5py.File(tmp_path / "clips" / "place_clips.hdf5", "r") as fp:
        p = fp["data/demo_0"]
        assert p.attrs["instruction"] == "place it in the basket"
        assert p["actions"][0, 6] > 0 and p["actions"][-1, 6] < 0  # holding at start, released at the end
        assert p["dones"][-1] == 1 and p["dones"][:-1].sum() == 0
    on_disk = json.loads((tmp_path / "clips" / "manifest.json").read_text())
    assert on_disk["demos"] == m["demos"]
    # the expert's time in each local mode, and the budgets it supports (glovla.control.budgets)
    with h5py.File(demos, "r") as src:
        for row in m["demos"]:
            z = src[f"data/{row['demo']}/obs/object_center"][:, 2]
            lift = row["t_g0"] + row["grasp_steps"]
            assert z[lift] >= z[0] + 0.05 > z[lift - 1]  # the first lifted step
            assert row["t_gc"] < lift  # closed before it lifted
            assert row["place_steps"] == row["T"] - row["t_p0"] >= row["place_len"]
    assert s["budgets"] == {"N_grasp": 2 * max(r["grasp_steps"] for r in m["demos"]),
                            "N_place": 2 * max(r["place_steps"] for r in m["demos"])}


def test_official_layout_recovers_centers_by_replaying_states(demos, tmp_path, sim):
    off = tmp_path / "official.hdf5"
    _official_copy(demos, off)
    ours = extract([demos], tmp_path / "a", sim=sim, progress=False)["demos"]
    theirs = extract([off], tmp_path / "b", sim=sim, progress=False)["demos"]
    for a, b in zip(ours, theirs):
        assert (a["t_g0"], a["t_gc"], a["t_g1"], a["t_p0"], a["t_pr"], a["t_p1"]) == \
               (b["t_g0"], b["t_gc"], b["t_g1"], b["t_p0"], b["t_pr"], b["t_p1"])


def test_tight_radius_drops_demos_and_records_why(demos, tmp_path, sim):
    m = extract([demos], tmp_path / "c", config=ExtractionConfig(r_o=0.005, r_b=0.2), sim=sim, progress=False)
    assert m["summary"]["retained"] == 0
    assert all(r["reason"] and "r_o" in r["reason"] for r in m["demos"])
    with h5py.File(tmp_path / "c" / "grasp_clips.hdf5", "r") as f:
        assert len(f["data"]) == 0


def test_bad_input_names_file_demo_and_key(demos, tmp_path, sim):
    bad = tmp_path / "bad.hdf5"
    _official_copy(demos, bad)
    with h5py.File(bad, "r+") as f:
        del f["data/demo_1/states"]
    with pytest.raises(DemoFileError, match=r"bad.hdf5: demo_1/states: missing key"):
        extract([bad], tmp_path / "d", sim=sim, progress=False)
    assert not (tmp_path / "d" / "grasp_clips.hdf5").exists()  # nothing half-written


def test_extract_cli_json(demos, tmp_path, capsys):
    assert main(["extract", "--demos", str(demos), "--out", str(tmp_path / "e"), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["summary"]["retained"] == 2 and out["config"]["r_o"] == 0.2
