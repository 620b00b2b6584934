"""A study's report section from synthetic records (no simulator): tables, the heatmap, and the
HTML page in a real headless browser."""

from __future__ import annotations

import json
import re

from glovla.evaluation.protocol import RecordStore
from glovla.evaluation.report import write_report
from glovla.studies.plan import StudyConfig, build


def _study(tmp_path):
    plan = build(StudyConfig(study="offsets", policy="oracle", params=("z_g",), levels=(0, 16),
                             conditions=("clean", "clutter-1"), episodes=2))
    (tmp_path / "study.json").write_text(json.dumps(plan.to_dict()))
    store = RecordStore(tmp_path / "eval")
    for pid, ok in (("oracle", (True, True)), ("oracle|z_g=0.2", (False, True))):
        for scene in (None, "clutter-1"):
            for init, success in enumerate(ok):
                store.append({"suite": "libero_object" if scene is None else "libero_challenge", "scene": scene,
                              "task": "alphabet_soup", "init_index": init, "run": 0, "method": "glovla",
                              "policy_id": pid, "success": success, "error": None, "policy_queries": 6,
                              "policy_time_s": 0.01, "renders": 12, "steps": 100, "wall_s": 1.0})
    return tmp_path / "eval"


def test_the_study_tables_lay_out_the_cells(tmp_path):
    tables = write_report([_study(tmp_path)], tmp_path / "rep")
    rows = tables["study_offsets_z_g"]["rows"]
    assert tables["study_offsets_z_g"]["header"] == ["level", "z_g (m)", "Eq. 12 (grasp)", "clean", "clutter-1"]
    assert rows == [["base", "0.120", "-", "100 % (2)", "100 % (2)"], ["+16 λ", "0.200", "-", "50 % (2)", "50 % (2)"]]
    assert (tmp_path / "rep" / "study_offsets_z_g.tex").is_file()
    page = (tmp_path / "rep" / "report.html").read_text()
    assert "Handoff offset z_g" in page and page.count("data:image/png;base64,") == 4  # 3 report plots + heatmap


def test_the_study_section_renders_in_headless_chromium(tmp_path, chromium_page):
    write_report([_study(tmp_path)], tmp_path / "rep")
    loaded, page = chromium_page(tmp_path / "rep" / "report.html")
    m = re.fullmatch(r"tables=(\d+) images=(\d+) videos=\d+ broken=(\d+)", loaded)
    assert m, f"the report's load script did not run (mark: {loaded!r})"
    tables, images, broken = map(int, m.groups())
    assert (tables, images, broken) == (6, 4, 0)  # Tables I-III, cost, failures, the study
    assert "Handoff offset z_g" in page


def test_radius_and_data_efficiency_tables_from_records(tmp_path):
    from glovla.evaluation.protocol import policy_id_of
    from glovla.studies.run import resolve
    from glovla.studies.tables import study_tables

    def write(plan, outcomes):
        d = tmp_path / plan.config.study
        (d / "eval").mkdir(parents=True)
        (d / "study.json").write_text(json.dumps(plan.to_dict()))
        store = RecordStore(d / "eval")
        for cell, ok in zip(plan.cells, outcomes):
            for run in range(2):
                for e, success in enumerate(ok[run]):
                    store.append({"suite": "libero_object", "scene": None, "task": "alphabet_soup",
                                  "init_index": 2 * run + e, "run": run, "method": cell.method,
                                  "policy_id": policy_id_of(resolve(cell.policy, d)), "success": success})
        return d

    radius = build(StudyConfig(study="radius", demos="d.hdf5", pairs=("10,10", "20,20"), conditions=("clean",),
                               runs=2, episodes=2))
    d = write(radius, [((True, True), (True, False)), ((False, False), (False, False))])
    rows = study_tables(d, RecordStore(d / "eval").load())["study_radius"]["rows"]
    assert rows == [["(10, 10)", "75.0 ± 35.4 (4)"], ["(20, 20)", "0.0 ± 0.0 (4)"]]
    de = build(StudyConfig(study="data-efficiency", num_demos=10, demo_counts=(10,), conditions=("clean",),
                           runs=2, episodes=2))
    d = write(de, [((False, False), (True, False)), ((True, True), (True, True))])  # FullVLA, GloVLA
    rows = study_tables(d, RecordStore(d / "eval").load())["study_data_efficiency"]["rows"]
    assert rows == [["10", "FullVLA", "25.0 ± 35.4 (4)", "-"], ["10", "GloVLA", "100.0 ± 0.0 (4)", "-"],
                    ["10", "GloVLA - FullVLA", "+75.0", "-"]]
