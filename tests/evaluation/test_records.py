"""Episode records: one definition, a schema version, older records read unchanged, unreadable
lines left out with a reason."""

import gzip
import json
from pathlib import Path

import pytest

from glovla.evaluation.protocol import RecordStore
from glovla.evaluation.records import SCHEMA, EpisodeRecord, RecordError, read_record
from glovla.evaluation.tables import load_records, table1, table2, table3

RESULTS = Path(__file__).resolve().parents[2] / "docs/results/libero_challenge"
V1 = {"suite": "libero_object", "scene": None, "task": "milk", "init_index": 3, "seed": 7, "method": "glovla",
      "policy_id": "ckpt:x", "success": True, "error": None, "steps": 93, "run": 0}


def test_a_version_1_record_reads_into_the_current_schema():
    r = read_record(dict(V1))
    assert r["schema"] == SCHEMA == 7
    assert r["contacts"] is None and r["paths"] == []  # not measured before schema 4
    assert r["worker_pid"] is None and r["finished_unix_s"] is None  # not written before schema 5
    assert r["weights"] is None and r["weights_adopted"] is False  # not kept before schemas 6 and 7
    assert {k: r[k] for k in V1} == V1  # nothing it had changes
    assert r["handoffs"] == [] and r["corruption"] is None and r["traceback"] is None  # defaults for the rest
    assert read_record({**V1, "extra_from_a_newer_writer": 1})["extra_from_a_newer_writer"] == 1


def test_record_round_trip_and_defaults():
    rec = EpisodeRecord(suite="libero_challenge", task="ketchup", init_index=0, method="fullvla", policy_id="p",
                        scene="clutter-3", seed=1, success=True, steps=120)
    d = rec.to_dict()
    assert d["schema"] == SCHEMA and d["steps_per_mode"] == {} and d["error"] is None
    assert EpisodeRecord.from_dict(json.loads(json.dumps(d))) == rec
    a, b = EpisodeRecord("s", "t", 0, "glovla", "p"), EpisodeRecord("s", "t", 0, "glovla", "p")
    a.handoffs.append({"t": 1})
    assert b.handoffs == []  # no shared mutable defaults


@pytest.mark.parametrize("bad, match", [
    ({k: v for k, v in V1.items() if k != "task"}, r"lacks \['task'\]"),
    ({**V1, "success": "yes"}, "true or false"),
    ({**V1, "schema": 99}, "newer than this glovla"),
    ({**V1, "schema": 0}, "int >= 1"),
    ([1, 2], "JSON object"),
])
def test_unreadable_records_name_the_problem(bad, match):
    with pytest.raises(RecordError, match=match):
        read_record(bad)


def test_the_store_skips_lines_that_are_not_records_and_says_which(tmp_path, capsys):
    store = RecordStore(tmp_path / "ev")
    store.append(V1)
    with open(store.path, "a", encoding="utf-8") as fh:
        fh.write("not json\n")
        fh.write(json.dumps({"task": "milk"}) + "\n")
        fh.write(json.dumps({**V1, "init_index": 4})[:-5])  # a torn last line: ignored silently
    rows = store.load()
    assert [r["init_index"] for r in rows] == [3]
    assert [n for n, _ in store.unreadable] == [2, 3] and "not JSON" in store.unreadable[0][1]
    assert len(load_records([tmp_path / "ev"])) == 1
    err = capsys.readouterr().err
    assert "2 lines are not episode records" in err and "line 2" in err


def test_load_records_does_not_create_a_missing_directory(tmp_path):
    with pytest.raises(FileNotFoundError, match="no records.jsonl"):
        load_records([tmp_path / "nope"])
    assert not (tmp_path / "nope").exists()


@pytest.mark.parametrize("recipe", ["robust", "robust_bg"])
def test_committed_records_give_the_committed_tables(recipe, tmp_path):
    """The committed sweeps' records (the robust set's from schema 1 on, written by the sweep's
    first revision; the shipped robust_bg set's) load into the report's committed tables."""
    dirs = []
    for gz in sorted((RESULTS / f"records/{recipe}").glob("*.jsonl.gz")):  # what save.sh / run.sh save report on
        d = tmp_path / gz.name.removesuffix(".jsonl.gz")
        d.mkdir()
        (d / "records.jsonl").write_bytes(gzip.decompress(gz.read_bytes()))
        if recipe == "robust":
            assert all("schema" not in json.loads(line) for line in (d / "records.jsonl").read_text().splitlines()[:50])
        dirs.append(d)
    assert [d.name for d in dirs] == ["challenge", "clean"]
    recs = load_records(dirs)
    committed = json.loads((RESULTS / f"{recipe}/tables.json").read_text())
    for name, fn in (("table2", table2), ("table3", table3), ("table1", table1)):
        assert fn(recs)["rows"] == committed[name]["rows"], name


def test_report_on_an_empty_or_garbage_records_file_fails_and_writes_nothing(tmp_path, capsys):
    from glovla.cli import main

    for content in ("", "garbage\n{\"task\": 1}\n"):
        d = tmp_path / "ev"
        d.mkdir(exist_ok=True)
        (d / "records.jsonl").write_text(content)
        assert main(["report", str(d), "--out", str(tmp_path / "rep")]) == 2
        assert "nothing to report" in capsys.readouterr().err
        assert not (tmp_path / "rep").exists()
