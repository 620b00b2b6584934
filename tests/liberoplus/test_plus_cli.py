"""`glovla plus list|render` and `glovla eval --suite libero_plus_object`: one episode per variant, from init 0."""

import json

import pytest

from glovla.cli import main
from glovla.evaluation.protocol import RecordStore

B = "pick_up_the_milk_and_place_it_in_the_basket"


def test_list_counts_axes_and_names_variants(plus_data, capsys):
    assert main(["plus", "list"]) == 0
    out = capsys.readouterr().out
    assert "2518 variants: 1765 reproduced exactly, 753 approximately" in out and "Camera Viewpoints" in out
    assert main(["plus", "list", "--variants", "noise", "milk", "--json"]) == 0
    got = json.loads(capsys.readouterr().out)["variants"]
    assert got and {(v["axis"], v["task"], v["exact"]) for v in got} == {("noise", B, True)}
    assert main(["plus", "list", "--variants", "fog"]) == 2
    assert "unknown LIBERO-Plus key 'fog'" in capsys.readouterr().err


def test_eval_rejects_runs_for_libero_plus(plus_data, tmp_path, capsys):
    assert main(["eval", "--suite", "libero_plus_object", "--scenes", "camera", "--method", "glovla",
                 "--policy", "oracle", "--runs", "5", "--out", str(tmp_path)]) == 2
    assert "evaluates each variant once" in capsys.readouterr().err
    assert main(["eval", "--suite", "libero_plus_object", "--scenes", "language", "--tasks", "nope",
                 "--method", "glovla", "--policy", "oracle", "--out", str(tmp_path)]) == 2


@pytest.mark.sim
def test_eval_runs_each_variant_once_on_its_own_task(plus_data, tmp_path, capsys):
    names = [B + "_view_0_0_100_0_0_initstate_78", B + "_language_1_view_0_0_100_0_0_initstate_0",
             "pick_up_the_butter_and_place_it_in_the_basket_level2_sample1"]
    assert main(["eval", "--suite", "libero_plus_object", "--scenes", *names, "--method", "glovla",
                 "--policy", "oracle", "--out", str(tmp_path), "--json"]) == 0
    recs = RecordStore(tmp_path).load()
    by = {r["scene"]: r for r in recs}
    assert set(by) == set(names)
    assert by[names[0]]["task"] == "milk" and by[names[2]]["task"] == "butter"
    assert all(r["init_index"] == 0 and r["run"] == 0 and r["error"] is None for r in recs)
    assert by[names[1]]["instruction"] != "pick up the milk and place it in the basket"
    assert by[names[1]]["target"] == {"by": "privileged", "object": "milk_1"}
    assert all(r["success"] for r in recs)  # the oracle policies solve the exact axes here
