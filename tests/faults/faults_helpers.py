"""Fault injection: runs of the real command line on a file system that fails under them.

A private mount namespace (``unshare -m``, needs root) holds a small tmpfs; ``fill`` leaves it
without a free byte, so every write fails with ENOSPC the way a full disk does. Each test asserts
the exit status, a one-line message without a traceback, and the files left behind.
"""

from __future__ import annotations

import shlex
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

FULL_FS = "mount -t tmpfs -o size=16m tmpfs {d} && (dd if=/dev/zero of={d}/.fill bs=4k 2>/dev/null || true)"


def _tmpfs_available() -> bool:
    if shutil.which("unshare") is None:
        return False
    probe = "d=$(mktemp -d); mount -t tmpfs -o size=64k tmpfs $d && umount $d; rc=$?; rmdir $d; exit $rc"
    return subprocess.run(["unshare", "-m", "sh", "-c", probe], capture_output=True).returncode == 0


needs_tmpfs = pytest.mark.skipif(not _tmpfs_available(), reason="needs `unshare -m` (root) for a private tmpfs")


def glovla_cmd(*args: str) -> str:
    """A shell command line running ``glovla ARGS``; an argument starting with ``$D/`` is left for
    the shell to expand (the full tmpfs of :func:`on_full_disk`)."""
    def word(a: str) -> str:
        return f'"{a}"' if a.startswith("$D/") else shlex.quote(a)

    return " ".join([shlex.quote(sys.executable), "-m", "glovla.cli", *map(word, args)])


def on_full_disk(mount: Path, script: str, timeout: int = 600) -> dict:
    """Run ``script`` (shell; ``$D`` = the full tmpfs at ``mount``) in a private mount namespace.

    ``script`` may print the file listing of ``$D`` with ``LIST``; returns rc, stdout, stderr.
    """
    mount.mkdir(parents=True, exist_ok=True)
    d = shlex.quote(str(mount))
    body = (f"D={d}; {FULL_FS.format(d=d)} || exit 97; "
            f"LIST() {{ echo '--- files'; (cd $D && find . -mindepth 1 ! -name .fill | sort); echo '---'; }}; "
            + script)
    r = subprocess.run(["unshare", "-m", "sh", "-c", body], capture_output=True, text=True, timeout=timeout)
    return {"rc": r.returncode, "stdout": r.stdout, "stderr": r.stderr}


def listing(stdout: str, k: int = 0) -> list[str]:
    """The ``k``-th ``LIST`` output of a run: paths relative to the tmpfs."""
    blocks = stdout.split("--- files\n")[1:]
    return [line for line in blocks[k].split("---")[0].splitlines() if line]


def synthetic_demo_file(path: Path, task: str, demos: int, steps: int, seed: int) -> Path:
    """A demo file in our layout without the simulator: random 32 px images (incompressible, so
    the files are large enough to fill a small disk), random actions in [-1, 1] with the gripper
    closing a third of the way in."""
    import numpy as np

    from glovla.datafile import write_demos
    from glovla.sim import get_task

    rng = np.random.default_rng(seed)
    rows = []
    for i in range(demos):
        acts = np.clip(rng.normal(0, 0.3, (steps, 7)), -1, 1)
        acts[:, 6] = np.where(np.arange(steps) < steps // 3, -1.0, 1.0)
        rows.append(({"init_index": i, "seed": i, "success": True}, {
            "actions": acts, "states": rng.normal(size=(steps, 10)), "eef_pos": rng.normal(size=(steps, 3)),
            "eef_quat": np.tile([1.0, 0, 0, 0], (steps, 1)), "gripper_qpos": np.full((steps, 2), 0.02),
            "joint_pos": np.zeros((steps, 7)), "object_center": np.zeros((steps, 3)),
            "basket_center": np.ones((steps, 3)),
            "image": rng.integers(0, 255, (steps, 32, 32, 3), dtype=np.uint8),
            "wrist_image": rng.integers(0, 255, (steps, 32, 32, 3), dtype=np.uint8)}))
    return write_demos(path, {"task": task, "instruction": get_task(task).instruction}, rows)
