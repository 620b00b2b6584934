"""Protocol: run/episode planning, seeds, the resumable JSONL store, run-level statistics."""

import json

import pytest

from glovla.evaluation.protocol import RecordStore, evaluate, plan, summarize
from glovla.evaluation.records import MACHINE_FIELDS
from glovla.policies.factory import parse_spec


def test_plan_splits_the_50_init_states_into_5_runs_of_10():
    jobs = plan(["alphabet_soup"], runs=5, episodes=10, method="glovla", policy_spec="oracle", seed=0, image_size=64)
    assert len(jobs) == 50
    assert [j["init_index"] for j in jobs] == list(range(50))
    assert [j["run"] for j in jobs[:11]] == [0] * 10 + [1]
    again = plan(["alphabet_soup"], 5, 10, "fullvla", "expert", 0, 64)
    assert [j["seed"] for j in jobs] == [j["seed"] for j in again]  # seeds do not depend on the method
    with pytest.raises(ValueError, match="exceeds the 50 official init states"):
        plan(["milk"], 6, 10, "glovla", "oracle", 0, 64)
    last = plan(["alphabet_soup"], 1, 10, "glovla", "oracle", 0, 64, first_run=4)  # run 4 alone: 40-49
    assert [(j["run"], j["init_index"], j["seed"]) for j in last] == [(j["run"], j["init_index"], j["seed"])
                                                                      for j in jobs[40:]]
    with pytest.raises(ValueError, match="exceeds the 50 official init states"):
        plan(["milk"], 2, 10, "glovla", "oracle", 0, 64, first_run=4)


@pytest.mark.faults
def test_store_ignores_a_torn_last_line_and_keeps_the_latest_record(tmp_path):
    s = RecordStore(tmp_path)
    base = {"suite": "libero_object", "scene": None, "task": "milk", "method": "glovla", "policy_id": "p"}
    s.append({**base, "init_index": 0, "success": False, "error": "boom"})
    s.append({**base, "init_index": 0, "success": True, "error": None})
    s.append({**base, "init_index": 1, "success": True, "error": None})
    with open(s.path, "a") as fh:
        fh.write('{"suite": "libero_object", "task": "mi')  # a crash mid-write
    latest = s.latest()
    assert len(latest) == 2
    assert latest[("libero_object", None, "milk", 0, "glovla", "p")]["success"] is True
    # the rerun's record after the torn line is kept, not glued to it
    s.append({**base, "init_index": 2, "success": True, "error": None})
    s.append({**base, "init_index": 3, "success": False, "error": None})
    assert sorted(k[3] for k in s.latest()) == [0, 1, 2, 3]


@pytest.mark.faults
def test_duplicated_record_lines_count_once_in_tables_and_resumption(tmp_path):
    """A records file with lines copied twice (a hand merge, a restored backup): one episode each."""
    from glovla.evaluation.tables import load_records, table1

    s = RecordStore(tmp_path)
    base = {"suite": "libero_object", "scene": None, "task": "milk", "method": "glovla", "policy_id": "p", "run": 0}
    for i, ok in enumerate((True, False)):
        s.append({**base, "init_index": i, "success": ok, "error": None})
    lines = s.path.read_text().splitlines(keepends=True)
    s.path.write_text(lines[0] + lines[0] + lines[1] + lines[0])  # the success three times
    recs = load_records([tmp_path])
    assert sorted(r["init_index"] for r in recs) == [0, 1]
    assert table1(recs)["rows"][0] == ["Milk", "-", "50.0", "-"]  # 1 of 2, not 3 of 4
    assert len(s.latest()) == 2


def test_summary_is_mean_and_sample_std_over_runs_and_errors_are_apart():
    recs = []
    for run, succ in enumerate([[1] * 10, [1] * 5 + [0] * 5]):
        for s in succ:
            recs.append({"method": "glovla", "policy_id": "p", "task": "milk", "scene": None, "run": run,
                         "success": bool(s), "error": None, "policy_queries": 4, "policy_time_s": 0.1,
                         "wall_s": 2.0, "steps": 100})
    recs.append({**recs[0], "error": "server gone", "success": False})
    (row,) = summarize(recs)["rows"]
    assert row["success_mean"] == 75.0 and row["success_std"] == pytest.approx(35.355, abs=1e-3)
    assert row["episodes"] == 20 and row["errors"] == 1 and row["success"] == 75.0


def test_policy_specs():
    assert parse_spec("glovla", "vla:ck") == {"grasp": "ckpt:ck/grasp", "place": "ckpt:ck/place"}
    assert parse_spec("glovla", "ckpt:ck") == {"grasp": "ckpt:ck/grasp", "place": "ckpt:ck/place"}
    assert parse_spec("glovla", "grasp=vla:a,place=oracle") == {"grasp": "vla:a", "place": "oracle"}
    assert parse_spec("fullvla", "expert") == {"full": "expert"}
    with pytest.raises(ValueError, match="missing"):
        parse_spec("glovla", "grasp=vla:a")
    with pytest.raises(ValueError, match="roles for fullvla"):
        parse_spec("fullvla", "grasp=vla:a")


@pytest.mark.faults
@pytest.mark.sim
def test_rerunning_resumes_and_retries_only_errors(tmp_path):
    jobs = plan(["tomato_sauce"], runs=1, episodes=2, method="glovla", policy_spec="oracle", seed=0, image_size=64)
    first = evaluate(jobs, tmp_path, progress=False)
    assert [r["success"] for r in first] == [True, True]
    lines = (tmp_path / "records.jsonl").read_text().splitlines()
    # turn the second record into an error: the next run retries it and only it
    bad = json.loads(lines[1])
    bad["error"], bad["success"] = "RuntimeError: server gone", False
    (tmp_path / "records.jsonl").write_text(lines[0] + "\n" + json.dumps(bad) + "\n")
    second = evaluate(jobs, tmp_path, progress=False)
    assert [r["success"] for r in second] == [True, True] and all(r["error"] is None for r in second)
    assert len((tmp_path / "records.jsonl").read_text().splitlines()) == 3
    assert {k: v for k, v in second[1].items() if k not in MACHINE_FIELDS} == \
           {k: v for k, v in first[1].items() if k not in MACHINE_FIELDS}


@pytest.mark.sim
def test_videos_only_for_the_named_tasks(tmp_path):
    jobs = plan(["butter", "tomato_sauce"], runs=1, episodes=1, method="glovla", policy_spec="oracle", seed=0,
                image_size=32)
    recs = evaluate(jobs, tmp_path, progress=False, videos=1, video_tasks=["butter"])
    by_task = {r["task"]: r for r in recs}
    assert (tmp_path / by_task["butter"]["video"]).is_file()
    assert by_task["tomato_sauce"]["video"] is None  # (records of schema 2 name every field)
    assert not (tmp_path / "videos" / "glovla" / "clean" / "tomato_sauce_00.gif").exists()


def _fake_eval_job(calls: list, **extra):
    """An eval_job that records which init states ran and returns a successful record at once."""
    def fake(job):
        calls.append(job["init_index"])
        return {"suite": "libero_object", "scene": None, "task": job["task"], "init_index": job["init_index"],
                "method": job["method"], "policy_id": job["policy_id"], "success": True, "error": None,
                "run": job["run"], "transport_config": job["transport_config"], "seed": job["seed"],
                "image_size": job["image_size"], **extra}

    return fake


def test_records_made_under_other_transport_defaults_are_run_again(tmp_path, monkeypatch):
    """The policy id names only the overrides; a record made when a default differed (epsilon was
    0.02 m before it became 0.01 m) must not count as done for today's config."""
    from glovla.evaluation import protocol

    calls = []
    monkeypatch.setattr(protocol, "eval_job", _fake_eval_job(calls))
    jobs = plan(["milk"], runs=1, episodes=2, method="glovla", policy_spec="oracle", seed=0, image_size=64)
    assert jobs[0]["transport_config"]["epsilon"] == 0.01 and jobs[0]["transport_config"]["rho_o"] == [0.0, 0.0]
    evaluate(jobs, tmp_path, progress=False)
    evaluate(jobs, tmp_path, progress=False)
    assert calls == [0, 1]  # the second call found both done
    lines = (tmp_path / "records.jsonl").read_text().splitlines()
    old = json.loads(lines[0])
    old["transport_config"] = {**old["transport_config"], "epsilon": 0.02}  # made under the old default
    older = json.loads(lines[1])
    del older["transport_config"]  # made before records carried the config
    (tmp_path / "records.jsonl").write_text(json.dumps(old) + "\n" + json.dumps(older) + "\n")
    recs = evaluate(jobs, tmp_path, progress=False)
    assert calls == [0, 1, 0, 1]
    assert [r["transport_config"]["epsilon"] for r in recs] == [0.01, 0.01]
    # another --seed or --image-size changes the episode: not done either
    evaluate(plan(["milk"], 1, 2, "glovla", "oracle", 7, 64), tmp_path, progress=False)
    assert calls == [0, 1, 0, 1, 0, 1]
    evaluate(plan(["milk"], 1, 2, "glovla", "oracle", 7, 128), tmp_path, progress=False)
    assert calls == [0, 1, 0, 1, 0, 1, 0, 1]
    evaluate(plan(["milk"], 1, 2, "glovla", "oracle", 7, 128), tmp_path, progress=False)
    assert calls == [0, 1, 0, 1, 0, 1, 0, 1]  # and the same plan again is done


def test_render_profiles_in_the_plan_and_in_what_counts_as_done(tmp_path, monkeypatch):
    """faithful and reference frames are the same pixels, so their records (and those made before
    profiles existed) count for each other; fast frames differ: own policy id, never done for
    a faithful job."""
    from glovla.evaluation import protocol

    calls = []

    def fake_eval_job(job):
        calls.append((job["render_profile"], job["init_index"]))
        return {"suite": "libero_object", "scene": None, "task": job["task"], "init_index": job["init_index"],
                "method": job["method"], "policy_id": job["policy_id"], "success": True, "error": None,
                "run": job["run"], "transport_config": job["transport_config"], "seed": job["seed"],
                "image_size": job["image_size"], "render_profile": job["render_profile"]}

    monkeypatch.setattr(protocol, "eval_job", fake_eval_job)
    faithful = plan(["milk"], 1, 2, "glovla", "oracle", 0, 64)
    assert {j["render_profile"] for j in faithful} == {"faithful"} and faithful[0]["policy_id"] == "oracle"
    fast = plan(["milk"], 1, 2, "glovla", "oracle", 0, 64, render_profile="fast")
    assert {j["policy_id"] for j in fast} == {"oracle|render=fast"}
    with pytest.raises(ValueError, match="render profile"):
        plan(["milk"], 1, 2, "glovla", "oracle", 0, 64, render_profile="quick")
    evaluate(plan(["milk"], 1, 2, "glovla", "oracle", 0, 64, render_profile="reference"), tmp_path, progress=False)
    evaluate(faithful, tmp_path, progress=False)
    assert calls == [("reference", 0), ("reference", 1)]  # same pixels: done
    lines = [json.loads(x) for x in (tmp_path / "records.jsonl").read_text().splitlines()]
    lines[0]["render_profile"] = "fast"  # as if made with other pixels (and the same policy id)
    del lines[1]["render_profile"]  # made before profiles: robosuite's renderer
    (tmp_path / "records.jsonl").write_text("".join(json.dumps(r) + "\n" for r in lines))
    evaluate(faithful, tmp_path, progress=False)
    assert calls[2:] == [("faithful", 0)]


def test_records_made_under_other_physics_versions_are_run_again(tmp_path, monkeypatch):
    """A record made under another mujoco / robosuite / LIBERO version is not done; one from before
    records kept versions is (it cannot tell, and the sweeps' older records stay usable)."""
    from glovla.evaluation import protocol
    from glovla.evaluation.records import package_versions

    calls = []
    monkeypatch.setattr(protocol, "eval_job", _fake_eval_job(calls, versions=package_versions()))
    jobs = plan(["milk"], runs=1, episodes=3, method="glovla", policy_spec="oracle", seed=0, image_size=64)
    evaluate(jobs, tmp_path, progress=False)
    assert calls == [0, 1, 2] and package_versions()["mujoco"]
    lines = [json.loads(x) for x in (tmp_path / "records.jsonl").read_text().splitlines()]
    lines[0]["versions"] = {**lines[0]["versions"], "mujoco": "2.3.7"}  # another simulator
    del lines[1]["versions"]  # from before versions were recorded
    (tmp_path / "records.jsonl").write_text("".join(json.dumps(x) + "\n" for x in lines))
    calls.clear()
    evaluate(jobs, tmp_path, progress=False)
    assert calls == [0]


def test_a_target_identifier_other_than_privileged_joins_glovla_policy_ids_only():
    base = plan(["milk"], 1, 1, "glovla", "oracle", 0, 64)
    lang = plan(["milk"], 1, 1, "glovla", "oracle", 0, 64, target="language")
    full = plan(["milk"], 1, 1, "fullvla", "expert", 0, 64, target="language")
    assert base[0]["target"] == "privileged" and "target" not in base[0]["policy_id"]
    assert lang[0]["policy_id"] == base[0]["policy_id"] + "|target=language" and lang[0]["target"] == "language"
    assert full[0]["target"] == "privileged" and "target" not in full[0]["policy_id"]
    with pytest.raises(KeyError, match="unknown target identifier"):
        plan(["milk"], 1, 1, "glovla", "oracle", 0, 64, target="vlm")


def test_a_step_limit_other_than_the_suites_joins_the_policy_id(tmp_path, monkeypatch):
    """Episodes cut short (``--max-steps``) never count as the protocol's, nor the other way round."""
    from glovla.evaluation import protocol

    base = plan(["milk"], 1, 1, "glovla", "oracle", 0, 64)
    short = plan(["milk"], 1, 1, "glovla", "oracle", 0, 64, max_steps=40)
    assert base[0]["max_steps"] is None and base[0]["policy_id"] == "oracle"
    assert short[0]["max_steps"] == 40 and short[0]["policy_id"] == "oracle|max_steps=40"
    calls = []
    monkeypatch.setattr(protocol, "eval_job", _fake_eval_job(calls))
    evaluate(base, tmp_path, progress=False)
    evaluate(short, tmp_path, progress=False)  # not done by the full-length record
    assert calls == [0, 0]
    for bad in (0, -5):
        with pytest.raises(ValueError, match="--max-steps must be >= 1"):
            plan(["milk"], 1, 1, "glovla", "oracle", 0, 64, max_steps=bad)


def test_a_transport_field_added_later_counts_as_its_default_in_older_records(tmp_path, monkeypatch):
    """Records written before ``recovery`` existed are done for recovery 0 and not for recovery 1."""
    from glovla.evaluation import protocol

    calls = []
    monkeypatch.setattr(protocol, "eval_job", _fake_eval_job(calls))
    jobs = plan(["milk"], runs=1, episodes=1, method="glovla", policy_spec="oracle", seed=0, image_size=64)
    evaluate(jobs, tmp_path, progress=False)
    rec = json.loads((tmp_path / "records.jsonl").read_text())
    del rec["transport_config"]["recovery"]  # as an older revision wrote it
    (tmp_path / "records.jsonl").write_text(json.dumps(rec) + "\n")
    evaluate(jobs, tmp_path, progress=False)
    assert calls == [0]  # done
    rec["transport_config"]["gone_field"] = 1  # a field this revision does not know: not the same config
    (tmp_path / "records.jsonl").write_text(json.dumps(rec) + "\n")
    evaluate(jobs, tmp_path, progress=False)
    assert calls == [0, 0]
    retry = plan(["milk"], 1, 1, "glovla", "oracle", 0, 64, transport={"recovery": 1})
    assert retry[0]["policy_id"] == "oracle|recovery=1"
    evaluate(retry, tmp_path, progress=False)
    assert calls == [0, 0, 0]


@pytest.mark.sim
def test_records_do_not_depend_on_workers_or_on_the_working_parent(tmp_path):
    """Longest-first batches, reused scenes and this process working beside a spawned one give
    the records of one worker running the plan in order (every field but the machine's)."""
    import os

    jobs = plan(["butter"], runs=1, episodes=1, method="glovla", policy_spec="oracle", seed=0, image_size=32,
                scenes=[None, "clutter-2"])
    runs = {name: evaluate(jobs, tmp_path / name, workers=w, progress=False, max_batch=1, parent_works=parent)
            for name, w, parent in (("one", 1, True), ("two", 2, True), ("spawned", 2, False))}
    pids = {name: {r["worker_pid"] for r in recs} for name, recs in runs.items()}
    assert pids["one"] == {os.getpid()}
    assert os.getpid() in pids["two"] and len(pids["two"]) == 2  # this process ran some, a spawned one the rest
    assert os.getpid() not in pids["spawned"] and len(pids["spawned"]) == 2

    def outcome(recs):
        return [{k: v for k, v in r.items() if k not in MACHINE_FIELDS} for r in recs]

    assert len(runs["one"]) == 2 and any(r["success"] for r in runs["one"])
    assert outcome(runs["two"]) == outcome(runs["one"]) == outcome(runs["spawned"])


def test_the_time_left_is_weighted_by_scene_cost():
    from glovla.evaluation.protocol import Remaining, episode_cost

    assert [episode_cost({"scene": s}) for s in (None, "clean", "clutter-1", "medium-01", "hard-01")] == \
        [1.0, 1.0, 1.0, 1.3, 2.0]
    now = [100.0]
    left = Remaining(total_cost=2.0 * 2 + 1.0 * 6, clock=lambda: now[0])  # 2 hard + 6 easy episodes
    assert left.seconds() is None and left.text() == "left: ?"
    now[0] += 60.0  # the two hard episodes took a minute: 4 cost units
    left.done(2.0)
    left.done(2.0)
    assert left.seconds() == pytest.approx(60.0 / 4 * 6)  # 90 s, not the 180 s an episode count says
    assert left.text() == "left ~2m by scene cost"
    now[0] += 7200.0
    assert left.text() == "left ~3h02m by scene cost"  # (7260 s / 4) x 6 = 10890 s = 181.5 min
    for _ in range(5):
        left.done(1.0)
    assert left.text() == "left ~13m by scene cost" and left.seconds() == pytest.approx(7260.0 / 9)  # 1 of 10 left
    left.done(1.0)
    assert left.seconds() == 0.0
    short = Remaining(total_cost=2.0, clock=lambda: now[0])
    now[0] += 10.0
    short.done(1.0)
    assert short.text() == "left ~10s by scene cost"
