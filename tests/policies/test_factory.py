"""The one policy-spec grammar of every --policy: schemes, roles and clear errors."""

import pytest

from glovla.policies.factory import make_policies, parse_spec, scheme_of


@pytest.mark.parametrize("spec, kind", [
    ("ckpt:runs/ck", "ckpt"), ("vla:runs/ck", "ckpt"), ("openpi://127.0.0.1:8000", "openpi"),
    ("gr00t://localhost:5555", "gr00t"), ("lerobot:/models/pi0", "lerobot"), ("oracle", "oracle"),
    ("expert", "expert"),
])
def test_schemes(spec, kind):
    assert scheme_of(spec) == kind


def test_unknown_scheme_lists_the_valid_ones():
    with pytest.raises(ValueError) as e:
        scheme_of("http://127.0.0.1:8000")
    assert "unknown policy spec 'http://127.0.0.1:8000'" in str(e.value)
    for s in ("ckpt:PATH", "openpi://HOST:PORT", "gr00t://HOST:PORT", "lerobot:PATH", "oracle", "expert"):
        assert s in str(e.value)
    with pytest.raises(ValueError, match="missing its argument"):
        scheme_of("ckpt:")


def test_one_remote_spec_plays_both_local_roles():
    assert parse_spec("glovla", "openpi://127.0.0.1:8000") == {
        "grasp": "openpi://127.0.0.1:8000", "place": "openpi://127.0.0.1:8000"}
    assert parse_spec("glovla", "grasp=gr00t://h:1,place=openpi://h:2") == {
        "grasp": "gr00t://h:1", "place": "openpi://h:2"}


def test_ckpt_dir_with_roles_or_one_checkpoint(tmp_path):
    (tmp_path / "single").mkdir()
    (tmp_path / "single" / "config.json").write_text("{}")
    one = f"ckpt:{tmp_path / 'single'}"
    assert parse_spec("glovla", one) == {"grasp": one, "place": one}
    (tmp_path / "both" / "grasp").mkdir(parents=True)
    assert parse_spec("glovla", f"ckpt:{tmp_path / 'both'}") == {
        "grasp": f"ckpt:{tmp_path / 'both' / 'grasp'}", "place": f"ckpt:{tmp_path / 'both' / 'place'}"}
    assert parse_spec("fullvla", one) == {"full": one}


def test_stand_ins_only_where_they_fit():
    with pytest.raises(ValueError, match="for FullVLA use 'expert'"):
        parse_spec("fullvla", "oracle")
    with pytest.raises(ValueError, match="for GloVLA use 'oracle'"):
        parse_spec("glovla", "expert")
    with pytest.raises(ValueError, match="unknown policy spec"):
        parse_spec("glovla", "grasp=oracle,place=pi0")


def test_remote_clients_are_built_without_connecting_and_cached():
    from glovla.policies.clients.gr00t import Gr00tClientPolicy
    from glovla.policies.clients.openpi import OpenPIClientPolicy

    cache = {}
    # nothing listens on these ports: building must not connect (connections open on first use)
    a = make_policies("glovla", "grasp=openpi://127.0.0.1:9,place=gr00t://127.0.0.1:9", sim=None, cache=cache)
    assert isinstance(a["grasp"], OpenPIClientPolicy) and isinstance(a["place"], Gr00tClientPolicy)
    b = make_policies("glovla", "grasp=openpi://127.0.0.1:9,place=gr00t://127.0.0.1:9", sim=None, cache=cache)
    assert a["grasp"] is b["grasp"] and a["place"] is b["place"]
    with pytest.raises(ValueError, match="port must be an integer"):
        make_policies("fullvla", "openpi://127.0.0.1:99999", sim=None)
    for spec in ("openpi://127.0.0.1:0", "gr00t://127.0.0.1:0"):  # not silently the default port
        with pytest.raises(ValueError, match="port 0 names no server"):
            make_policies("fullvla", spec, sim=None)
    assert make_policies("fullvla", "openpi://127.0.0.1", sim=None)["full"].uri.endswith(":8000")  # no port: default


def test_the_cache_shares_a_build_between_local_roles_but_not_with_the_full_episode_role(monkeypatch):
    import glovla.policies.factory as F

    built = []
    monkeypatch.setattr(F, "_build", lambda spec, sim, role, seed: built.append(role) or object())
    cache = {}
    g = make_policies("glovla", "openpi://127.0.0.1:9", sim=None, cache=cache)
    f = make_policies("fullvla", "openpi://127.0.0.1:9", sim=None, cache=cache)
    assert g["grasp"] is g["place"] and f["full"] is not g["grasp"]  # lerobot builds them differently
    assert built == ["grasp", "full"]
    assert make_policies("fullvla", "openpi://127.0.0.1:9", sim=None, cache=cache)["full"] is f["full"]


def test_lerobot_spec_fails_clearly_without_a_checkpoint(tmp_path):
    with pytest.raises(FileNotFoundError, match="not a LeRobot pretrained_model directory"):
        make_policies("fullvla", f"lerobot:{tmp_path}", sim=None)


def test_the_scheme_registry_drives_parsing_help_and_serving():
    from glovla.policies.factory import REGISTRY, scheme, servable_schemes, spec_help

    assert [s.name for s in REGISTRY] == ["ckpt", "openpi", "gr00t", "lerobot", "oracle", "expert"]
    assert scheme("vla:x").name == "ckpt" and scheme("  oracle ").name == "oracle"
    assert scheme("oracle").privileged and not scheme("openpi://h:1").privileged
    assert spec_help() == "ckpt:PATH | openpi://HOST:PORT | gr00t://HOST:PORT | lerobot:PATH | oracle | expert"
    assert "oracle" not in spec_help(servable_only=True)
    assert servable_schemes() == ("ckpt:PATH", "vla:PATH", "openpi://HOST:PORT", "gr00t://HOST:PORT", "lerobot:PATH")
    with pytest.raises(ValueError, match="missing its argument"):
        scheme("ckpt:")
    with pytest.raises(ValueError, match="unknown policy spec"):
        scheme("oracle2")


def test_remote_specs_take_timeouts_and_retries_as_a_query():
    from glovla.policies.factory import spec_identity

    p = make_policies("fullvla", "openpi://127.0.0.1:9?timeout=2.5&retries=0&connect_timeout=1", sim=None)["full"]
    assert (p.request_timeout_s, p.retries, p.connect_timeout_s) == (2.5, 0, 1.0) and p.uri == "ws://127.0.0.1:9"
    g = make_policies("glovla", "grasp=gr00t://127.0.0.1:9?timeout=3,place=oracle", sim=None)["grasp"]
    assert g.timeout_ms == 3000
    for bad, match in (("openpi://h:9?wait=1", "unknown option 'wait'"), ("openpi://h:9?timeout=x", "not a number"),
                       ("openpi://h:9?timeout=0", "must be > 0"), ("gr00t://h:9?retries=-1", "must be >= 0"),
                       ("gr00t://h:9?connect_timeout=1", "openpi option")):
        with pytest.raises(ValueError, match=match):
            make_policies("fullvla", bad, sim=None)
    # client settings do not change what names the policy in records
    assert spec_identity("openpi://h:9?timeout=2") == "openpi://h:9"
    assert spec_identity("grasp=gr00t://h:9?retries=1,place=ckpt:a?b") == "grasp=gr00t://h:9,place=ckpt:a?b"


def test_eval_policy_ids_leave_out_client_settings():
    from glovla.evaluation.protocol import plan

    jobs = plan(["ketchup"], 1, 1, "fullvla", "openpi://127.0.0.1:9?timeout=5", seed=0, image_size=64)
    assert jobs[0]["policy_id"] == "openpi://127.0.0.1:9" and jobs[0]["policy"].endswith("?timeout=5")


def test_serve_on_a_port_in_use_or_a_foreign_host_is_a_clear_error(capsys):
    import socket

    from glovla.policies.server import ServeConfig, run_server

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        port = s.getsockname()[1]
        assert run_server(ServeConfig(policy="zero", host="127.0.0.1", port=port)) == 2
        assert f"cannot serve on 127.0.0.1:{port}" in capsys.readouterr().err
    assert run_server(ServeConfig(policy="zero", host="no-such-host.invalid", port=0)) == 2
    assert "cannot serve on no-such-host.invalid" in capsys.readouterr().err
