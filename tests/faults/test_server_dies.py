"""A policy server killed in the middle of an evaluation: the episodes it misses are recorded as
errors (rc 3, counted), none is counted as a plain failure, and a rerun against a live server
runs exactly those again."""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import time

import pytest

pytestmark = [pytest.mark.faults, pytest.mark.sim]


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _serve(port: int) -> subprocess.Popen:
    proc = subprocess.Popen([sys.executable, "-m", "glovla.cli", "serve", "--policy", "zero", "--port", str(port)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, start_new_session=True)
    deadline = time.time() + 60
    while time.time() < deadline:
        with socket.socket() as s:
            if s.connect_ex(("127.0.0.1", port)) == 0:
                return proc
        time.sleep(0.1)
    proc.kill()
    raise AssertionError(f"server did not start: {proc.stderr.read()[-2000:]}")


def test_a_server_killed_mid_evaluation(tmp_path):
    port = _free_port()
    out = tmp_path / "ev"
    cmd = [sys.executable, "-m", "glovla.cli", "eval", "--method", "fullvla", "--policy",
           f"openpi://127.0.0.1:{port}?timeout=5&retries=0&connect_timeout=2", "--tasks", "ketchup", "--runs", "1",
           "--episodes", "3", "--image-size", "64", "--max-steps", "60", "--out", str(out)]
    server = _serve(port)
    ev = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 600
    records = out / "records.jsonl"
    while ev.poll() is None and time.time() < deadline and not (records.is_file() and records.read_text().strip()):
        time.sleep(0.1)  # the first episode is recorded
    os.killpg(server.pid, signal.SIGKILL)
    server.wait()
    stdout, stderr = ev.communicate(timeout=600)
    first = [json.loads(x) for x in records.read_text().splitlines()]
    assert ev.returncode == 3, stderr[-2000:]
    errored = [r for r in first if r["error"]]
    assert len(first) == 3 and 1 <= len(errored) <= 2, [r["error"] for r in first]
    assert all(not r["success"] for r in errored) and "Traceback" not in stderr
    assert f"{len(errored)} of 3 episodes ended in an error (exit 3)" in stderr
    server = _serve(port)
    try:
        again = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    finally:
        os.killpg(server.pid, signal.SIGKILL)
        server.wait()
    assert again.returncode == 0, again.stderr[-2000:]
    lines = [json.loads(x) for x in records.read_text().splitlines()]
    assert len(lines) == 3 + len(errored)  # only the errored episodes ran again
    latest = {r["init_index"]: r for r in lines}
    assert sorted(latest) == [0, 1, 2] and all(r["error"] is None for r in latest.values())
