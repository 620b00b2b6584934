"""Shared fixtures. Simulator tests are marked ``sim``; they share one LiberoSim per session."""

import os
from pathlib import Path

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")


@pytest.fixture(scope="session")
def sim():
    from glovla.scenes import simulator
    from glovla.sim import SimConfig

    s = simulator(SimConfig(image_size=64))
    yield s
    s.close()


def _chromium_page(url, profile, timeout_s=120.0):
    """Open ``url`` in headless Chromium and wait, in real time, for the page's ``data-loaded`` mark.

    Returns ``(loaded, html)``: the ``<body data-loaded>`` value ("" if it never appeared within
    ``timeout_s``) and the page's HTML at that moment. Talks the DevTools protocol over
    ``--remote-debugging-pipe`` (JSON messages ended by NUL on fds 3 and 4) instead of ``--dump-dom``,
    whose virtual-time budget can run out before the videos decode when the cores are busy.
    """
    import fcntl
    import json
    import select
    import shutil
    import subprocess
    import time

    exe = shutil.which("chromium") or shutil.which("chromium-browser")
    to_child, from_us = os.pipe()   # the browser reads commands on its fd 3
    to_us, from_child = os.pipe()   # and writes replies on its fd 4
    high = [fcntl.fcntl(fd, fcntl.F_DUPFD_CLOEXEC, 10) for fd in (to_child, from_child)]
    os.close(to_child)
    os.close(from_child)
    to_child, from_child = high     # above 4, so the redirections below cannot close each other

    # bash puts the pipe ends on fds 3 and 4, then becomes the browser
    redirect = f'exec "$0" "$@" 3<&{to_child} 4>&{from_child} {to_child}<&- {from_child}>&-'
    proc = subprocess.Popen(
        ["bash", "-c", redirect, exe, "--headless", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
         "--autoplay-policy=no-user-gesture-required", "--remote-debugging-pipe",
         f"--user-data-dir={profile}", "about:blank"],
        pass_fds=(to_child, from_child),
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    os.close(to_child)
    os.close(from_child)
    deadline = time.monotonic() + timeout_s
    buf, ids = b"", iter(range(1, 1 << 30))

    def call(method, session=None, **params):
        nonlocal buf
        i = next(ids)
        msg = {"id": i, "method": method, "params": params} | ({"sessionId": session} if session else {})
        os.write(from_us, json.dumps(msg).encode() + b"\0")
        while True:
            while b"\0" in buf:
                raw, buf = buf.split(b"\0", 1)
                reply = json.loads(raw)
                if reply.get("id") == i:
                    if "error" in reply:
                        raise RuntimeError(f"{method}: {reply['error']}")
                    return reply["result"]
            left = deadline - time.monotonic()
            if left <= 0 or not select.select([to_us], [], [], left)[0]:
                raise TimeoutError(f"Chromium did not answer {method} within {timeout_s:.0f} s")
            chunk = os.read(to_us, 1 << 20)
            if not chunk:
                raise RuntimeError(f"Chromium exited (rc {proc.wait()}) before answering {method}")
            buf += chunk

    def value(session, expression):
        return call("Runtime.evaluate", session, expression=expression, returnByValue=True)["result"].get("value")

    try:
        target = call("Target.createTarget", url=url)["targetId"]
        session = call("Target.attachToTarget", targetId=target, flatten=True)["sessionId"]
        loaded = ""
        while not loaded and time.monotonic() < deadline:
            loaded = value(session, "document.body ? (document.body.dataset.loaded || '') : ''")
            if not loaded:
                time.sleep(0.2)
        deadline = time.monotonic() + 30  # time to read the page, whether or not the mark came
        return loaded, value(session, "document.documentElement.outerHTML")
    finally:
        try:
            call("Browser.close")
        except (RuntimeError, TimeoutError, OSError):
            pass
        for fd in (from_us, to_us):
            os.close(fd)
        try:
            proc.wait(timeout=20)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


@pytest.fixture
def chromium_page(tmp_path):
    """``open(path) -> (loaded, html)``: a report page in headless Chromium, once its load script ran."""
    import shutil

    if not (shutil.which("chromium") or shutil.which("chromium-browser")):
        pytest.skip("Chromium not installed (apt-get install chromium)")
    return lambda path: _chromium_page(Path(path).resolve().as_uri(), tmp_path / "chromium-profile")
