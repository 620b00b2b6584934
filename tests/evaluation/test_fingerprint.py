"""Weights fingerprints: records tell two trainings in one checkpoint path apart, a resumed
evaluation runs again what other weights made, and tables warn when they would mix."""

import hashlib
import json

from glovla.evaluation import fingerprint
from glovla.evaluation.fingerprint import digest, weight_files, weights_fingerprint
from glovla.evaluation.protocol import evaluate, plan
from glovla.evaluation.tables import load_records, mixed_weights


def _ckpt(d, weights: bytes = b"w1"):
    d.mkdir(parents=True, exist_ok=True)
    (d / "config.json").write_text("{}")
    (d / "model.safetensors").write_bytes(weights)
    return d


def test_the_digest_is_of_the_files_names_and_contents_not_their_paths(tmp_path):
    a, b = _ckpt(tmp_path / "a"), _ckpt(tmp_path / "b")
    fa = digest(weight_files(f"ckpt:{a}"))
    assert fa == hashlib.sha256(b"config.json\0{}\0model.safetensors\0w1\0").hexdigest()[:16]
    assert digest(weight_files(f"ckpt:{b}")) == fa  # same files elsewhere: same weights
    (b / "model.safetensors").write_bytes(b"w22")  # retrained in place
    assert digest(weight_files(f"ckpt:{b}")) != fa
    (b / "model.safetensors").write_bytes(b"w1")
    (b / "config.json").write_text('{"norm": 1}')  # the same tensors with other normalization stats
    assert digest(weight_files(f"ckpt:{b}")) != fa


def test_fingerprints_per_role_and_none_without_local_weights(tmp_path):
    root = tmp_path / "set"
    for role in ("grasp", "place", "full"):
        _ckpt(root / role, role.encode())
    loc = _ckpt(tmp_path / "loc", b"l")
    g = weights_fingerprint("glovla", f"ckpt:{root}")
    assert g == {"grasp": digest(weight_files(f"ckpt:{root / 'grasp'}")),
                 "place": digest(weight_files(f"ckpt:{root / 'place'}"))} and g["grasp"] != g["place"]
    full = [root / "full" / "config.json", root / "full" / "model.safetensors"]
    assert weights_fingerprint("fullvla", f"ckpt:{root / 'full'}") == {"full": digest(full)}
    assert weights_fingerprint("glovla", f"grasp=ckpt:{root / 'grasp'},place=oracle") == {"grasp": g["grasp"]}
    assert weights_fingerprint("glovla", "oracle") == {} and weights_fingerprint("fullvla", "expert") == {}
    assert weights_fingerprint("glovla", "openpi://127.0.0.1:1") == {}
    assert weights_fingerprint("glovla", f"ckpt:{tmp_path / 'nowhere'}") == {}  # the episode records the error
    with_loc = weights_fingerprint("glovla", f"ckpt:{root}", localizer=f"learned:{loc}")
    assert with_loc == {**g, "localizer": digest(fingerprint.localizer_files(f"learned:{loc}"))}
    assert weights_fingerprint("glovla", f"ckpt:{root}", localizer="noisy:2") == g


def _fake_eval_job(calls: list):
    def fake(job):
        calls.append(job["init_index"])
        return {"suite": "libero_object", "scene": None, "task": job["task"], "init_index": job["init_index"],
                "method": job["method"], "policy_id": job["policy_id"], "success": True, "error": None,
                "run": job["run"], "transport_config": job["transport_config"], "seed": job["seed"],
                "image_size": job["image_size"], "weights": job["weights"]}

    return fake


def _glovla_plan(tmp_path, monkeypatch, episodes: int):
    """``(calls, root, out, jobs)``: a GloVLA plan over a two-checkpoint set whose episodes a fake
    ``eval_job`` records in ``calls`` (init states), evaluated into ``out``."""
    from glovla.evaluation import protocol

    calls = []
    monkeypatch.setattr(protocol, "eval_job", _fake_eval_job(calls))
    root = tmp_path / "set"
    _ckpt(root / "grasp", b"g")
    _ckpt(root / "place", b"p")

    def jobs():
        return plan(["milk"], runs=1, episodes=episodes, method="glovla", policy_spec=f"ckpt:{root}", seed=0,
                    image_size=64)

    return calls, root, tmp_path / "eval", jobs


def test_a_checkpoint_retrained_in_place_is_evaluated_again(tmp_path, monkeypatch, capsys):
    calls, root, out, jobs = _glovla_plan(tmp_path, monkeypatch, episodes=2)
    first = evaluate(jobs(), out, progress=False)
    assert calls == [0, 1] and {json.dumps(r["weights"]) for r in first} == {json.dumps(jobs()[0]["weights"])}
    evaluate(jobs(), out, progress=False)
    assert calls == [0, 1]  # same weights: done
    (root / "place" / "model.safetensors").write_bytes(b"p-retrained")
    capsys.readouterr()
    second = evaluate(jobs(), out, progress=False)
    assert calls == [0, 1, 0, 1]
    assert "2 recorded episodes" in capsys.readouterr().err
    assert second[0]["weights"]["place"] != first[0]["weights"]["place"]
    assert second[0]["weights"]["grasp"] == first[0]["weights"]["grasp"]
    # a record from before fingerprints were kept: its weights are unknown, so it runs again
    lines = [json.loads(x) for x in (out / "records.jsonl").read_text().splitlines()]
    del lines[-1]["weights"]
    (out / "records.jsonl").write_text("".join(json.dumps(x) + "\n" for x in lines))
    evaluate(jobs(), out, progress=False)
    assert calls == [0, 1, 0, 1, 1]
    # policies without local weights: older records without the field stay done
    oracle = plan(["milk"], runs=1, episodes=1, method="glovla", policy_spec="oracle", seed=0, image_size=64)
    evaluate(oracle, tmp_path / "o", progress=False)
    rec = json.loads((tmp_path / "o" / "records.jsonl").read_text())
    assert rec["weights"] == {}
    del rec["weights"]
    (tmp_path / "o" / "records.jsonl").write_text(json.dumps(rec) + "\n")
    evaluate(oracle, tmp_path / "o", progress=False)
    assert calls == [0, 1, 0, 1, 1, 0]


def test_tables_warn_when_one_policy_id_holds_two_trainings(tmp_path, capsys):
    base = {"suite": "libero_object", "scene": None, "task": "milk", "method": "glovla", "policy_id": "ckpt:x",
            "success": True, "run": 0}
    recs = [{**base, "init_index": 0, "weights": {"grasp": "a"}}, {**base, "init_index": 1, "weights": {"grasp": "b"}},
            {**base, "init_index": 2, "weights": None}, {**base, "method": "fullvla", "init_index": 0, "weights": None}]
    assert mixed_weights(recs) == {("glovla", "ckpt:x"): 2}
    assert mixed_weights(recs[:1] + recs[2:]) == {}
    (tmp_path / "records.jsonl").write_text("".join(json.dumps(r) + "\n" for r in recs))
    capsys.readouterr()
    assert len(load_records([tmp_path])) == 4
    err = capsys.readouterr().err
    assert "policy 'ckpt:x' were made with 2 different weights" in err


def test_adopt_weights_keeps_unfingerprinted_records_and_nothing_else(tmp_path, monkeypatch, capsys):
    calls, _, out, jobs = _glovla_plan(tmp_path, monkeypatch, episodes=4)
    evaluate(jobs(), out, progress=False)
    assert calls == [0, 1, 2, 3]
    lines = [json.loads(x) for x in (out / "records.jsonl").read_text().splitlines()]
    del lines[0]["weights"], lines[1]["weights"]  # 0, 1: written before fingerprints were kept
    lines[2]["weights"] = {"grasp": "0" * 16, "place": "1" * 16}  # 2: another training
    del lines[3]["weights"]
    lines[3]["error"] = "RuntimeError: boom"  # 3: unfingerprinted, but it failed
    (out / "records.jsonl").write_text("".join(json.dumps(x) + "\n" for x in lines))
    capsys.readouterr()
    recs = evaluate(jobs(), out, progress=False, adopt_weights=True)
    assert "adopted 2 recorded episodes" in capsys.readouterr().err
    assert calls == [0, 1, 2, 3, 2, 3]  # other weights and the error run again; 0 and 1 are kept
    want = jobs()[0]["weights"]
    assert [r["weights"] for r in recs] == [want] * 4
    assert [r["weights_adopted"] for r in recs] == [True, True, False, False]
    evaluate(jobs(), out, progress=False)  # stamped in the file: no flag needed from now on
    assert calls == [0, 1, 2, 3, 2, 3]
    capsys.readouterr()
    assert len(load_records([out])) == 4
    assert "2 of these 4 records carry a weights fingerprint stamped afterwards" in capsys.readouterr().err
