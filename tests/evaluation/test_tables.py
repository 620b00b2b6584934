"""Tables from records alone: values, formats, the difference column."""

import json

from glovla.evaluation.protocol import RecordStore
from glovla.evaluation.tables import cost_table, load_records, table1, to_csv, to_latex, to_markdown, write_report


def _records():
    rows = []
    for method, per_run in (("fullvla", [8, 6]), ("glovla", [10, 9])):
        for run, k in enumerate(per_run):
            for e in range(10):
                rows.append({"suite": "libero_object", "scene": None, "task": "milk", "init_index": run * 10 + e,
                             "run": run, "method": method, "policy_id": method, "success": e < k, "error": None,
                             "policy_queries": 30 if method == "fullvla" else 12, "policy_time_s": 0.1,
                             "renders": 60 if method == "fullvla" else 24, "steps": 200, "wall_s": 3.0})
    return rows


def test_table1_reports_mean_std_and_difference():
    t = table1(_records())
    assert t["header"] == ["task", "FullVLA", "GloVLA", "Δ (points)"]
    assert t["rows"][0] == ["Milk", "70.0 ± 14.1", "95.0 ± 7.1", "+25.0"]
    assert t["rows"][-1] == ["**Average**", "70.0", "95.0", "+25.0"]


def test_cost_table_and_formats():
    c = cost_table(_records())
    assert c["rows"][0][:5] == ["fullvla", "20", "0", "70.0", "30.0"]
    assert c["rows"][1][4] == "12.0" and c["rows"][1][6] == "24.0"
    md, csv_, tex = to_markdown(c), to_csv(c), to_latex(c)
    assert md.count("\n| glovla |") == 1 and csv_.splitlines()[0].startswith("method,episodes")
    assert r"\toprule" in tex and "success \\%" in tex


def test_write_report_from_a_records_directory(tmp_path):
    store = RecordStore(tmp_path / "ev")
    for r in _records():
        store.append(r)
    assert len(load_records([tmp_path / "ev"])) == 40
    write_report([tmp_path / "ev"], tmp_path / "rep")
    for name in ("table1", "cost"):
        for ext in ("md", "csv", "tex"):
            assert (tmp_path / "rep" / f"{name}.{ext}").stat().st_size > 50
    assert json.loads((tmp_path / "rep" / "tables.json").read_text())["table1"]["rows"][0][3] == "+25.0"
