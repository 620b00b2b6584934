import json
import os

import pytest

from glovla.io import atomic_path, write_json_atomic


def test_atomic_write_replaces_the_file(tmp_path):
    p = tmp_path / "x.json"
    write_json_atomic(p, {"a": 1})
    write_json_atomic(p, {"a": 2})
    assert json.loads(p.read_text()) == {"a": 2}
    assert [f.name for f in tmp_path.iterdir()] == ["x.json"]


@pytest.mark.faults
def test_a_crash_leaves_the_old_file_and_no_temporary(tmp_path):
    p = tmp_path / "x.txt"
    p.write_text("old")
    with pytest.raises(RuntimeError):
        with atomic_path(p) as tmp:
            tmp.write_text("half")
            raise RuntimeError("crash")
    assert p.read_text() == "old"
    assert [f.name for f in tmp_path.iterdir()] == ["x.txt"]


def test_missing_or_unwritable_directory_is_a_clear_error(tmp_path):
    with pytest.raises(FileNotFoundError, match="does not exist"):
        with atomic_path(tmp_path / "nope" / "x.txt"):
            pass
    (tmp_path / "afile").write_text("")
    with pytest.raises(FileNotFoundError, match="not a directory"):
        with atomic_path(tmp_path / "afile" / "x.txt"):
            pass
    ro = tmp_path / "ro"
    ro.mkdir()
    os.chmod(ro, 0o500)
    try:
        if os.access(ro, os.W_OK):  # root ignores permission bits
            pytest.skip("running as a user that can write anywhere")
        with pytest.raises(PermissionError, match="not writable"):
            with atomic_path(ro / "x.txt"):
                pass
    finally:
        os.chmod(ro, 0o700)


def test_atomic_files_get_the_usual_permissions(tmp_path):
    old = os.umask(0o022)
    try:
        write_json_atomic(tmp_path / "p.json", {})
    finally:
        os.umask(old)
    assert (tmp_path / "p.json").stat().st_mode & 0o777 == 0o644


def test_a_writer_that_recreates_the_file_still_gets_the_usual_permissions(tmp_path):
    """safetensors (and others) unlink and re-create the path they are given, with mode 0600."""
    old = os.umask(0o022)
    try:
        with atomic_path(tmp_path / "w.bin") as tmp:
            tmp.unlink()
            fd = os.open(tmp, os.O_WRONLY | os.O_CREAT, 0o600)
            os.write(fd, b"weights")
            os.close(fd)
    finally:
        os.umask(old)
    assert (tmp_path / "w.bin").read_bytes() == b"weights"
    assert (tmp_path / "w.bin").stat().st_mode & 0o777 == 0o644


def test_checkpoint_weights_are_not_private(tmp_path):
    torch = pytest.importorskip("torch")
    from glovla.policies.vla.checkpoint import save_checkpoint
    from glovla.policies.vla.model import ModelConfig, SmallVLA

    old = os.umask(0o022)
    try:
        torch.manual_seed(0)
        out = save_checkpoint(tmp_path / "ck", SmallVLA(ModelConfig(image_size=32)), {}, {})
    finally:
        os.umask(old)
    assert {p.name: p.stat().st_mode & 0o777 for p in out.iterdir()} == {"model.safetensors": 0o644,
                                                                          "config.json": 0o644}


@pytest.mark.faults
def test_jsonl_store_locks_out_a_second_writer_and_releases(tmp_path):
    from glovla.io import JsonlStore, StoreLockedError

    a, b = JsonlStore(tmp_path / "r.jsonl"), JsonlStore(tmp_path / "r.jsonl")
    with a.locked():
        with pytest.raises(StoreLockedError, match=f"pid {os.getpid()}"):
            with b.locked():
                pass
    with b.locked():  # released when the first run ended
        b.append({"x": 1})
    assert a.load() == [{"x": 1}]


def test_eval_into_a_directory_another_eval_is_writing_stops_before_running(tmp_path, capsys):
    from glovla.cli import main
    from glovla.evaluation.protocol import RecordStore

    with RecordStore(tmp_path / "ev").locked():
        rc = main(["eval", "--method", "glovla", "--policy", "oracle", "--tasks", "ketchup", "--runs", "1",
                   "--episodes", "1", "--out", str(tmp_path / "ev")])
    assert rc == 2
    assert "being written by another glovla process" in capsys.readouterr().err
    assert RecordStore(tmp_path / "ev").load() == []


def test_output_dir_removes_only_what_it_made_and_only_on_failure(tmp_path):
    from glovla.io import output_dir

    with pytest.raises(RuntimeError):
        with output_dir(tmp_path / "a" / "b"):
            raise RuntimeError("job failed")
    assert not (tmp_path / "a").exists()
    with pytest.raises(RuntimeError):
        with output_dir(tmp_path / "k") as d:
            (d / "partial.txt").write_text("kept")  # a partial result is not debris
            raise RuntimeError("job failed")
    assert (tmp_path / "k" / "partial.txt").is_file()
    with output_dir(tmp_path / "ok") as d:
        pass
    assert d.is_dir()


def test_remove_stale_temporaries_takes_only_the_named_files_temporaries(tmp_path):
    from glovla.io import remove_stale_temporaries

    for n in ("a.json", ".a.json.k3j4h5g6.json.tmp", ".a.json.lock", ".b.json.x1y2z3w4.json.tmp", ".a.jsonl"):
        (tmp_path / n).write_text("x")
    removed = remove_stale_temporaries(tmp_path, ["a.json"])
    assert [p.name for p in removed] == [".a.json.k3j4h5g6.json.tmp"]
    assert sorted(p.name for p in tmp_path.iterdir()) == [".a.json.lock", ".a.jsonl", ".b.json.x1y2z3w4.json.tmp",
                                                          "a.json"]
