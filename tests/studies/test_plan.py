"""Study plans: cells, steps and costs of the three studies, and Eq. 12's prediction per offset."""

from __future__ import annotations

from pathlib import Path

import pytest

from glovla.studies.plan import CONDITIONS, StudyConfig, build, describe

SHIPPED = Path(__file__).resolve().parents[2] / "src/glovla/assets/policies/libero_object"


def test_offsets_plan_has_one_shared_base_and_the_papers_levels():
    plan = build(StudyConfig(study="offsets", policy=f"ckpt:{SHIPPED}"))
    assert plan.steps == ()  # evaluation only
    assert len(plan.cells) == 4 * 8 + 1
    over = {(c.label["param"], c.label["level"]): dict(c.transport) for c in plan.cells}
    assert over[("base", 0)] == {}
    assert over[("rho_o", -8)] == {"rho_o": (-0.04, 0.0)}  # along x, lambda = 5 mm
    assert over[("rho_b", 16)] == {"rho_b": (0.16, 0.0)}  # lambda = 1 cm
    assert over[("z_g", -16)] == {"z_g": 0.04} and over[("z_p", 2)] == {"z_p": 0.19}
    assert build(StudyConfig(study="offsets", policy="oracle", axis="y")).cells[0].transport == {"rho_o": (0.0, -0.04)}
    assert plan.episodes == 33 * len(CONDITIONS) * 10
    assert plan.cost_s(2) == pytest.approx(plan.cost_s(1) / 2)


def test_the_dry_run_states_eq12s_prediction_per_offset_before_anything_runs():
    """With the shipped radii (r_o 0.20 m, r_b 0.30 m) and epsilon 0.01 m, only z_g = 0.20 m puts the
    grasp handoff outside its clips' sphere (0.01 + 0.20 > 0.20)."""
    lines = describe(build(StudyConfig(study="offsets", policy=f"ckpt:{SHIPPED}")), 1).splitlines()
    pred = {ln.split()[1]: ln.rsplit(": ", 1)[1] for ln in lines if "Eq. 12" in ln}
    assert len(pred) == 32  # every swept cell, not the base
    assert pred["param=z_g,level=16|glovla"] == "outside"
    assert {k for k, v in pred.items() if v != "covered"} == {"param=z_g,level=16|glovla"}
    assert "(grasp)" in next(ln for ln in lines if "param=rho_o,level=8|" in ln)
    assert "(place)" in next(ln for ln in lines if "param=z_p,level=-16|" in ln)
    made = describe(build(StudyConfig(study="radius", demos="d.hdf5")), 1)
    assert "Eq. 12" not in made  # no offsets study


def test_radius_and_data_efficiency_plans_train_what_each_cell_needs():
    radius = build(StudyConfig(study="radius", demos="d.hdf5"))
    kinds = [s.kind for s in radius.steps]
    assert kinds.count("extract") == 8 and kinds.count("train") == 16 and "demos" not in kinds  # a given file
    ext = {s.dir: s.args for s in radius.steps if s.kind == "extract"}
    assert ext["clips/ro10-rb25"] == {"demos": "d.hdf5", "r_o": 0.1, "r_b": 0.25}
    de = build(StudyConfig(study="data-efficiency"))
    assert [s.kind for s in de.steps][:1] == ["demos"]  # recorded by the expert
    assert [s.args["num"] for s in de.steps if s.kind == "subset"] == [10, 30, 50]
    assert [(c.label["demos"], c.method) for c in de.cells] == [
        (n, m) for n in (10, 30, 50) for m in ("fullvla", "glovla")]
    assert "estimated total" in describe(de, 2)
    assert {s.args["augment"] for s in de.steps if s.kind == "train"} == {"robust"}  # the main recipe
    assert "masks" not in [s.kind for s in de.steps]


def test_a_recipe_that_replaces_backgrounds_masks_the_recorded_demos_before_anything_reads_them():
    de = build(StudyConfig(study="data-efficiency", augment="robust_bg"))
    kinds = [s.kind for s in de.steps]
    assert kinds[:2] == ["demos", "masks"] and kinds.count("masks") == 1
    demos, masks = de.steps[:2]
    assert masks.args["demos"] == f"@/{demos.dir}/alphabet_soup_demo.hdf5" and masks.cost_s > 0
    assert {s.args["augment"] for s in de.steps if s.kind == "train"} == {"robust_bg"}
    radius = build(StudyConfig(study="radius", augment="robust_bg", demos="d.hdf5"))
    assert "masks" not in [s.kind for s in radius.steps]  # a given file is not rewritten (run() checks it)
    with pytest.raises(ValueError, match="unknown augmentation recipe"):
        StudyConfig(study="radius", augment="fancy")


def test_a_given_demo_file_without_masks_is_refused_before_any_work(tmp_path):
    import h5py

    from glovla.errors import InvalidValueError
    from glovla.studies.run import run

    f = tmp_path / "d.hdf5"
    with h5py.File(f, "w") as h:
        h.create_group("data/demo_0/obs")
    plan = build(StudyConfig(study="radius", augment="robust_bg", demos=str(f), pairs=("10,20",)))
    with pytest.raises(InvalidValueError, match="glovla demos masks"):
        run(plan, tmp_path / "out", progress=False)
    assert not (tmp_path / "out").exists()


def test_selections_and_bad_settings_are_refused():
    tiny = build(StudyConfig(study="offsets", policy="oracle", params=("z_g",), levels=(0, 16), conditions=("clean",)))
    assert [c.key() for c in tiny.cells] == ["param=base,level=0|glovla", "param=z_g,level=16|glovla"]
    with pytest.raises(ValueError, match="leaves no cell"):
        build(StudyConfig(study="offsets", policy="oracle", levels=(3,)))
    with pytest.raises(ValueError, match="needs --policy"):
        build(StudyConfig(study="offsets"))
    with pytest.raises(ValueError, match="unknown offset parameters"):
        StudyConfig(study="offsets", params=("yaw",))
    with pytest.raises(ValueError, match="expected R_O,R_B"):
        StudyConfig(study="radius", pairs=("10",))
    with pytest.raises(ValueError, match="takes the first 50 demos"):
        StudyConfig(study="data-efficiency", num_demos=20)
    with pytest.raises(ValueError, match="unknown study"):
        StudyConfig(study="speed")


def test_eq12_predicts_which_offsets_leave_the_shipped_clips(tmp_path):
    """Shipped radii r_o = 0.20 m, r_b = 0.30 m, epsilon = 0.01 m: z_g + 16 lambda = 0.20 m puts
    the grasp handoff 0.21 m from the center, outside; z_g + 8 lambda (0.16 m) and every rho_o
    level stay inside; every place-side level (|delta_b| <= 0.26 m) stays inside."""
    import json
    from dataclasses import asdict

    from glovla.studies.tables import load_plan, offsets_tables

    plan = build(StudyConfig(study="offsets", policy=f"ckpt:{SHIPPED}"))
    (tmp_path / "study.json").write_text(json.dumps(plan.to_dict()))
    assert asdict(load_plan(tmp_path).config) == asdict(plan.config)
    tables = offsets_tables(load_plan(tmp_path), {}, tmp_path)
    pred = {(name, row[0]): row[2] for name, t in tables.items() for row in t["rows"]}
    assert pred[("study_offsets_z_g", "+16 λ")] == "outside"
    assert pred[("study_offsets_z_g", "+8 λ")] == "covered"
    assert {v for (n, _), v in pred.items() if n == "study_offsets_rho_o"} == {"covered"}
    assert {v for (n, _), v in pred.items() if n in ("study_offsets_rho_b", "study_offsets_z_p")} == {"covered"}
    assert tables["study_offsets_z_g"]["rows"][0][3] == "-"  # no records yet


def test_the_localization_study_has_one_noisy_cell_per_sigma_over_the_chosen_tasks():
    from glovla.studies.plan import SIGMAS_CM, StudyConfig, build

    plan = build(StudyConfig("localization", policy="ckpt:x", conditions=("clean",), episodes=20))
    assert [c.localizer for c in plan.cells] == [f"noisy:{s:g}" for s in SIGMAS_CM]
    assert plan.episodes == 6 * 20
    every = build(StudyConfig("localization", task="all", policy="ckpt:x", conditions=("clean",), episodes=20))
    assert every.episodes == 6 * 10 * 20
    with pytest.raises(ValueError, match="needs --policy"):
        build(StudyConfig("localization"))
    with pytest.raises(KeyError):
        StudyConfig("offsets", task="all")  # 'all' tasks only for the localization study
    with pytest.raises(ValueError, match="sigmas"):
        StudyConfig("localization", sigmas=(-1.0,))


def test_eq12_coverage_of_a_3d_gaussian_error():
    import math

    from glovla.studies.tables import chi3_cdf, predicted_coverage

    assert chi3_cdf(1.0, 1.0) == pytest.approx(math.erf(1 / math.sqrt(2)) - math.sqrt(2 / math.pi) * math.exp(-0.5))
    assert chi3_cdf(0.05, 0.0) == 1.0 and chi3_cdf(0.0, 0.01) == 0.0
    assert chi3_cdf(10.0, 1.0) == pytest.approx(1.0)
    margins = {"grasp": 0.05, "place": 0.10}
    assert predicted_coverage(0.0, margins) == 1.0
    s = 0.02 * math.sqrt(1 + 1 / 16)
    assert predicted_coverage(0.02, margins) == pytest.approx(chi3_cdf(0.05, s) * chi3_cdf(0.10, s))
    assert predicted_coverage(0.02, {"grasp": None, "place": 0.1}) is None


def test_a_study_train_job_trains_with_its_recipe(monkeypatch):
    from glovla.policies.vla import train as T
    from glovla.policies.vla.config import PRESETS

    seen = {}

    def fake_train(data, out, cfg, progress):
        seen["cfg"] = cfg
        return {"out": out, "final_loss": 0.0, "s_per_step": 0.0}

    monkeypatch.setattr(T, "train", fake_train)
    T.train_job({"data": ["x"], "out": "o", "steps": 3, "seed": 1, "augment": "robust_bg"})
    assert seen["cfg"].augment == PRESETS["robust_bg"] and seen["cfg"].threads == 1
    T.train_job({"data": ["x"], "out": "o", "steps": 3, "seed": 1})  # older plans: the robust recipe
    assert seen["cfg"].augment == PRESETS["robust"]
