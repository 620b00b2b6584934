"""Which weights an evaluated policy ran with: a content fingerprint per role.

Records name a checkpoint by its path (``ckpt:runs/x``), and a directory retrained in place holds
other weights under the same path. So each record also keeps ``weights``: per role (``grasp``,
``place``, ``full``, and ``localizer`` for a learned localizer) the first
:data:`FINGERPRINT_HEX` hex digits of a SHA-256 over the files its loader reads. A resumed
evaluation counts a recorded episode as done only when the fingerprints match, so episodes of
two trainings never mix in one table; policies without local weights (remote servers, the
privileged oracle and expert) have no entry.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

#: hex digits kept of each SHA-256 (64 bits: collisions between two trainings are not a concern)
FINGERPRINT_HEX = 16
#: the files a small-VLA or learned-localizer checkpoint directory is loaded from
CHECKPOINT_FILES = ("config.json", "model.safetensors")

_CACHE: dict[tuple, str] = {}


def digest(files) -> str:
    """SHA-256 over ``files`` (name and content of each, in sorted order), first
    :data:`FINGERPRINT_HEX` hex digits; cached per (path, size, mtime) in this process."""
    paths = sorted(Path(f) for f in files)
    stamp = tuple((str(p.resolve()), p.stat().st_size, p.stat().st_mtime_ns) for p in paths)
    if stamp not in _CACHE:
        h = hashlib.sha256()
        for p in paths:
            h.update(p.name.encode() + b"\0")
            with open(p, "rb") as f:
                for block in iter(lambda: f.read(1 << 20), b""):
                    h.update(block)
            h.update(b"\0")
        _CACHE[stamp] = h.hexdigest()[:FINGERPRINT_HEX]
    return _CACHE[stamp]


def _checkpoint_files(root: Path) -> list[Path]:
    return [root / name for name in CHECKPOINT_FILES if (root / name).is_file()]


def weight_files(spec: str) -> list[Path]:
    """The files one role's policy spec loads its weights from; ``[]`` when it has none here
    (a remote or privileged policy, or a directory that does not exist: the episode then records
    the error)."""
    from glovla.policies.factory import scheme_of

    kind = scheme_of(spec)
    if kind not in ("ckpt", "lerobot"):
        return []
    root = Path(spec.split(":", 1)[1])
    if not root.is_dir():
        return []
    if kind == "ckpt":
        return _checkpoint_files(root)
    # a LeRobot pretrained_model directory: its config, weights and processor files
    return sorted(p for p in root.iterdir() if p.is_file() and p.suffix in (".json", ".safetensors"))


def localizer_files(spec: str | None) -> list[Path]:
    """The checkpoint files of a ``learned`` / ``learned:DIR`` localizer spec; ``[]`` for others."""
    if not spec or not (spec == "learned" or spec.startswith("learned:")):
        return []
    from glovla.localization.learned import SHIPPED

    return _checkpoint_files(Path(spec.split(":", 1)[1]) if ":" in spec else SHIPPED)


def weights_fingerprint(method: str, policy_spec: str, localizer: str | None = None) -> dict[str, str]:
    """``{role: fingerprint}`` of the local weights ``policy_spec`` (and ``localizer``) load for
    ``method``; roles without local weights are left out."""
    from glovla.policies.factory import parse_spec

    out = {}
    for role, spec in parse_spec(method, policy_spec).items():
        files = weight_files(spec)
        if files:
            out[role] = digest(files)
    files = localizer_files(localizer)
    if files:
        out["localizer"] = digest(files)
    return out
