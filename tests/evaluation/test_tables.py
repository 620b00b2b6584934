"""Tables from records alone: values, formats, the difference column."""

import json

from glovla.evaluation.protocol import RecordStore
from glovla.evaluation.report import write_report
from glovla.evaluation.tables import (
    FAILURE_COLUMNS,
    cost_table,
    failure_phase,
    failure_table,
    load_records,
    table1,
    table2,
    table3,
    to_csv,
    to_latex,
    to_markdown,
)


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
    assert t["title"].startswith("Table I: LIBERO-Object, FullVLA vs GloVLA")


def test_table1_names_the_two_object_suite_and_its_pairs():
    pairs = [{**r, "suite": "libero_object_pairs", "task": "milk+cream_cheese"} for r in _records()]
    t = table1(pairs)
    assert t["title"].startswith("Table I: two-object tasks on LIBERO-Object's scenes, FullVLA vs GloVLA")
    assert t["rows"][0] == ["Milk+Cream Cheese", "70.0 ± 14.1", "95.0 ± 7.1", "+25.0"]
    both = table1(_records() + pairs)
    assert "LIBERO-Object and two-object tasks" in both["title"] and len(both["rows"]) == 3


def test_cost_table_and_formats():
    c = cost_table(_records())
    assert c["rows"][0][:5] == ["fullvla", "20", "0", "70.0", "30.0"]
    assert c["rows"][1][4] == "12.0" and c["rows"][1][6] == "24.0"
    assert c["header"][-1] == "contact steps / ep" and c["rows"][0][-1] == "-"  # not measured in these
    touched = [{**r, "contacts": {"steps": 2 * (i % 2), "objects": []}} for i, r in enumerate(_records())]
    assert [row[-1] for row in cost_table(touched)["rows"]] == ["1.0", "1.0"]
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


def _challenge_records():
    """FullVLA succeeds on 2 of 10 episodes per (scene, task), GloVLA on 9 - except clutter-1 (all)."""
    rows = []
    for scene in ("clutter-1", "clutter-2", "hard-01", "medium-02"):
        for task in ("milk", "butter"):
            for method, k in (("fullvla", 2), ("glovla", 10 if scene == "clutter-1" else 9)):
                for e in range(10):
                    rows.append({"suite": "libero_challenge", "scene": scene, "task": task, "init_index": e,
                                 "run": 0, "method": method, "policy_id": method, "success": e < k, "error": None,
                                 "policy_queries": 10, "policy_time_s": 0.1, "renders": 20, "steps": 150,
                                 "wall_s": 2.0})
    # an error is reported apart, never counted: this one would otherwise lower GloVLA on hard-01
    rows.append({**rows[-1], "init_index": 10, "success": False, "error": "RemotePolicyError: boom"})
    return rows


def test_table2_groups_by_difficulty_and_type():
    t = table2(_challenge_records())
    rows = {(r[0], r[1]): r for r in t["rows"]}
    assert rows[("All", "All challenge scenes")] == ["All", "All challenge scenes", "4", "20.0 ± 0.0",
                                                     "92.5 ± 5.0", "+72.5"]
    assert rows[("Easy", "Single perturbations")][2:] == ["2", "20.0 ± 0.0", "95.0 ± 7.1", "+75.0"]
    assert rows[("", "Clutter")][2:] == ["2", "20.0 ± 0.0", "95.0 ± 7.1", "+75.0"]
    assert rows[("Hard", "4-5 perturbations")][2:] == ["1", "20.0", "90.0", "+70.0"]
    assert ("", "Illumination") not in rows  # no records, no row


def test_table3_task_by_type():
    t = table3(_challenge_records())
    assert t["header"] == ["task", "clutter FullVLA", "clutter GloVLA"]
    assert t["rows"][0] == ["Butter", "20.0 ± 0.0", "95.0 ± 7.1"]  # official task order: butter before milk
    assert t["rows"][-1] == ["**Average**", "20.0 ± 0.0", "95.0 ± 0.0"]
    md = to_markdown(t)
    assert "| Butter | 20.0 ± 0.0 | 95.0 ± 7.1 |" in md


def test_report_writes_challenge_tables_only_with_challenge_records(tmp_path):
    clean, chal = tmp_path / "clean", tmp_path / "chal"
    for d, recs in ((clean, _records()), (chal, _challenge_records())):
        store = RecordStore(d)
        for r in recs:
            store.append(r)
    assert set(write_report([clean], tmp_path / "r1")) == {"table1", "cost", "failures"}
    assert set(write_report([clean, chal], tmp_path / "r2")) == {"table1", "cost", "failures", "table2", "table3"}
    assert (tmp_path / "r2" / "table2.tex").read_text().count(r"\\") >= 4


def _glovla(success, exits=None, timeline=None, error=None, task="milk"):
    r = {"task": task, "method": "glovla", "success": success, "error": error, "transport": {}}
    if exits is not None:
        r["exits"] = [{"t": t, "mode": m, "guard": g} for t, m, g in exits]
    if timeline is not None:
        r["mode_timeline"] = timeline
    return r


def test_failure_phase_is_the_first_spent_budget():
    lifted = [(16, "app", "handoff"), (60, "grasp", "lift")]
    assert failure_phase(_glovla(True, lifted)) is None
    assert failure_phase(_glovla(False, [(16, "app", "handoff"), (116, "grasp", "budget"),
                                         (140, "trans", "handoff"), (200, "place", "budget")])) == "grasp budget"
    timeline = [*lifted, (90, "trans", "handoff"), (150, "place", "budget")]
    assert failure_phase(_glovla(False, timeline)) == "place budget"
    assert failure_phase(_glovla(False, [(120, "app", "budget")])) == "app budget"
    assert failure_phase(_glovla(False, lifted)) == "step limit"  # 280 steps came first
    assert failure_phase(_glovla(False, [], error="RemotePolicyError: gone")) == "error"
    # recovery's early grasp check (fingers closed on nothing) is the grasp's failure, caught sooner
    assert failure_phase(_glovla(False, [(16, "app", "handoff"), (60, "grasp", "closed"), (76, "app", "handoff"),
                                         (100, "grasp", "lift")])) == "grasp budget"


def test_failure_phase_of_records_without_exits_reads_the_timeline():
    # budgets N_grasp = 100, N_place = 60 (as recorded): a 100-step grasp ran out; a 44-step one lifted
    ran = {"transport_config": {"N_app": 120, "N_grasp": 100, "N_trans": 120, "N_place": 60}}
    spent = [[0, "app"], [16, "grasp"], [116, "trans"], [145, "place"], [205, "end"]]
    lifted = [[0, "app"], [16, "grasp"], [60, "trans"], [90, "place"], [150, "end"]]
    assert failure_phase({**_glovla(False, timeline=spent), **ran}) == "grasp budget"
    assert failure_phase({**_glovla(False, timeline=lifted), **ran}) == "place budget"
    # the budgets the record ran under decide, not today's defaults
    longer = {"transport_config": {**ran["transport_config"], "N_place": 170}}
    assert failure_phase({**_glovla(False, timeline=lifted), **longer}) == "step limit"


def test_failure_table_counts_per_task_and_in_all():
    grasp_fail = [(16, "app", "handoff"), (116, "grasp", "budget")]
    recs = [_glovla(True, []), _glovla(False, grasp_fail), _glovla(False, grasp_fail, task="butter"),
            _glovla(False, [], error="boom", task="butter"), {**_glovla(False, grasp_fail), "method": "fullvla"}]
    t = failure_table(recs)
    assert t["header"][:4] == ["task", "episodes", "failures", "approach: budget spent"]
    rows = {r[0]: r for r in t["rows"]}
    #                       episodes failures app grasp trans place limit error
    assert rows["Butter"] == ["Butter", "2", "1", "0", "1", "0", "0", "0", "1"]
    assert rows["Milk"] == ["Milk", "2", "1", "0", "1", "0", "0", "0", "0"]  # the FullVLA record is not counted
    assert rows["**All**"][1:] == ["4", "2", "0", "2", "0", "0", "0", "1"]


def test_failure_phase_names_a_target_that_was_not_identified_first():
    missing = {**_glovla(False, []), "target": {"by": "language", "object": None, "reason": "names none"}}
    other = {**_glovla(False, []), "target": {"by": "language", "object": "butter_1"}}  # the task is milk
    right = {**_glovla(False, [(120, "app", "budget")]), "target": {"by": "language", "object": "milk_1"}}
    assert [failure_phase(r) for r in (missing, other, right)] == ["target", "target", "app budget"]
    assert list(FAILURE_COLUMNS)[0] == "target"


def test_the_target_column_appears_only_when_identification_failed():
    missing = {**_glovla(False, []), "target": {"by": "language", "object": None}}
    t = failure_table([_glovla(True, []), missing])
    assert t["header"][3] == "target: not identified"
    assert {r[0]: r for r in t["rows"]}["Milk"][:4] == ["Milk", "2", "1", "1"]


def test_table4_is_per_axis_with_the_episode_weighted_average():
    from glovla.evaluation.tables import table4

    b = "pick_up_the_milk_and_place_it_in_the_basket"
    cam, light = b + "_view_30_0_100_0_0_initstate_0", b + "_light_2"
    recs = []
    for method, wins in (("fullvla", (1, 0, 0, 0)), ("glovla", (1, 1, 1, 0))):
        # three camera episodes and one light episode per method
        for i, (scene, ok) in enumerate(zip([cam, cam, cam, light], wins)):
            recs.append({"suite": "libero_plus_object", "scene": scene, "task": "milk", "init_index": 0,
                         "method": method, "success": bool(ok), "error": None, "run": i})
    recs.append({**recs[0], "error": "boom"})
    recs.append({"suite": "libero_object", "scene": None, "task": "milk", "init_index": 0, "method": "glovla",
                 "success": False, "error": None})  # other suites are not counted
    t = table4(recs)
    assert t["header"] == ["method", "camera", "light ≈", "avg, exact variants", "avg, all ≈"]
    rows = {r[0]: r for r in t["rows"]}
    assert rows["FullVLA"][1:] == ["33.3 (3)", "0.0 (1)", "33.3 (3)", "25.0 (4)"]
    assert rows["GloVLA"][1:] == ["100.0 (3)", "0.0 (1)", "100.0 (3)", "75.0 (4)"]
    assert rows["Δ (points)"][1:] == ["+66.7", "+0.0", "+66.7", "+50.0"]
    assert "1 error episodes left out" in t["title"]


def test_scene_group_names_the_kind_of_every_suite():
    from glovla.evaluation.tables import scene_group

    assert [scene_group(s) for s in (None, "clean", "visual-shift-3", "clutter-1", "medium-02", "hard-10", "look-4")] \
        == ["clean", "clean", "visual_shift", "clutter", "medium", "hard", "validation looks"]
    assert scene_group("pick_up_the_butter_and_place_it_in_the_basket_view_30_15_150_2_350_initstate_0") == "camera"
