"""Scene specs and the registry: validation errors, the 50 shipped scenes, selection."""

import json

import pytest

from glovla.challenge import (
    LEVELS,
    TYPES,
    SceneSpecError,
    all_scenes,
    get_scene,
    parse_scene,
    select,
)
from glovla.challenge.registry import load_scene_file


def _scene(**kw):
    d = {"id": "x-1", "difficulty": "easy", "seed": 3, "perturbations": [{"type": "clutter", "severity": 2}]}
    d.update(kw)
    return d


def test_parse_valid_scene():
    s = parse_scene(_scene(perturbations=[{"type": "illumination", "severity": 4, "mode": "dark"}]))
    assert s.id == "x-1" and s.types == ("illumination",)
    p = s.get("illumination")
    assert p.severity == 4 and p.options["mode"] == "dark"
    assert p.params["dark_scale"] == LEVELS["illumination"][4]["dark_scale"]
    assert s.get("clutter") is None
    assert parse_scene(s.to_dict()) == s


@pytest.mark.parametrize("bad, msg", [
    ({"perturbations": [{"type": "fog", "severity": 1}]}, "unknown perturbation 'fog'"),
    ({"perturbations": [{"type": "clutter", "severity": 6}]}, "severity must be an integer in [1, 5]"),
    ({"perturbations": [{"type": "clutter", "severity": 0}]}, "severity must be an integer"),
    ({"perturbations": [{"type": "clutter", "severity": 2.5}]}, "severity must be an integer"),
    ({"perturbations": [{"type": "clutter"}]}, "missing field 'severity'"),
    ({"perturbations": [{"type": "clutter", "severity": 1, "mode": "dark"}]}, "clutter has no option 'mode'"),
    ({"perturbations": [{"type": "illumination", "severity": 1, "mode": "dim"}]}, "must be one of ['dark', 'bright']"),
    ({"perturbations": []}, "non-empty list"),
    ({"difficulty": "extreme"}, "difficulty must be one of"),
    ({"difficulty": "hard"}, "a hard scene combines 4..5 perturbation types, got 1"),
    ({"seed": -1}, "seed must be a non-negative integer"),
    ({"colour": "red"}, "unknown field(s) ['colour']"),
    ({"perturbations": [{"type": "clutter", "severity": 1}, {"type": "clutter", "severity": 2}],
      "difficulty": "medium"}, "given twice: ['clutter']"),
])
def test_parse_errors_name_the_problem(bad, msg):
    with pytest.raises(SceneSpecError) as e:
        parse_scene(_scene(**bad), source="x-1.json")
    assert msg in str(e.value)
    assert "x-1.json" in str(e.value)


def test_missing_id_is_reported():
    d = _scene()
    del d["id"]
    with pytest.raises(SceneSpecError, match="missing field 'id'"):
        parse_scene(d)


def test_file_name_must_match_id(tmp_path):
    f = tmp_path / "other.json"
    f.write_text(json.dumps(_scene()))
    with pytest.raises(SceneSpecError, match="file name must be the scene id"):
        load_scene_file(f)
    f2 = tmp_path / "broken.json"
    f2.write_text("{")
    with pytest.raises(SceneSpecError, match="not valid JSON"):
        load_scene_file(f2)


def test_the_fifty_scenes():
    scenes = all_scenes()
    assert len(scenes) == 50
    by = {d: [s for s in scenes if s.difficulty == d] for d in ("easy", "medium", "hard")}
    assert [len(by[d]) for d in by] == [30, 10, 10]
    for t in TYPES:  # 6 easy scenes of each type, each with that type alone
        assert sum(1 for s in by["easy"] if s.types == (t,)) == 6
    assert all(2 <= len(s.perturbations) <= 3 for s in by["medium"])
    assert all(4 <= len(s.perturbations) <= 5 for s in by["hard"])
    assert len({s.seed for s in scenes}) == 50
    for t in TYPES:  # every type appears in combined scenes too
        assert any(t in s.types for s in by["medium"] + by["hard"])


def test_lookup_and_selection():
    assert get_scene("hard-07").difficulty == "hard"
    assert get_scene("clutter-3").types == ("clutter",)
    with pytest.raises(KeyError, match="valid scenes"):
        get_scene("clutter-9")
    assert len(select(["easy"])) == 30
    obstr = select(["obstruction"])
    assert all("obstruction" in s.types for s in obstr) and len(obstr) > 6
    ids = [s.id for s in select(["hard-01", "clutter-1"])]
    assert ids == ["clutter-1", "hard-01"]  # registry order, not argument order
    assert len(select(None)) == 50


def test_short_names_for_captions():
    s = get_scene("hard-06")
    assert " ".join(p.short for p in s.perturbations) == "C5 D4 I4b V4 O3"


def test_a_scene_file_that_is_not_utf8_is_a_clear_error(tmp_path):
    from glovla.challenge import SceneSpecError
    from glovla.challenge.registry import load_scene_file

    bad = tmp_path / "latin.json"
    bad.write_bytes('{"id": "latin", "description": "caf\xe9"}'.encode("latin-1"))
    with pytest.raises(SceneSpecError, match="not UTF-8 text"):
        load_scene_file(bad)
