"""Policy specs: the strings every ``--policy`` takes, turned into policy objects.

=====================  ==================================================================
spec                   policy
=====================  ==================================================================
``ckpt:PATH``          our small VLA from a checkpoint directory (``vla:PATH`` is the same)
``openpi://HOST:PORT`` an openpi websocket policy server (``glovla serve`` speaks it too)
``gr00t://HOST:PORT``  a GR00T policy server (ZeroMQ request/reply)
``lerobot:PATH``       a LeRobot ``pretrained_model`` directory, in process (extra ``lerobot``)
``oracle``             privileged scripted local policies (GloVLA only; an upper bound)
``expert``             the privileged scripted expert as the full policy (FullVLA only)
=====================  ==================================================================

GloVLA needs a grasp and a place policy: ``grasp=SPEC,place=SPEC``, or one spec for both (a
remote VLA gets the phase instruction as its prompt, so one server can play both roles), or
``ckpt:DIR`` whose ``DIR/grasp`` and ``DIR/place`` are checkpoints. FullVLA needs one spec.
"""

from __future__ import annotations

from pathlib import Path
from urllib.parse import urlsplit

from glovla.policies.base import Policy

#: Spec schemes, for error messages and ``--help``.
SCHEMES = ("ckpt:PATH", "vla:PATH", "openpi://HOST:PORT", "gr00t://HOST:PORT", "lerobot:PATH", "oracle", "expert")


def _host_port(spec: str, default_port: int) -> tuple[str, int]:
    u = urlsplit(spec)
    if not u.hostname:
        raise ValueError(f"policy spec {spec!r}: expected {u.scheme}://HOST:PORT")
    try:
        port = u.port or default_port
    except ValueError:
        raise ValueError(f"policy spec {spec!r}: the port must be an integer in [1, 65535]") from None
    return u.hostname, port


def scheme_of(spec: str) -> str:
    """``ckpt``, ``openpi``, ``gr00t``, ``lerobot``, ``oracle`` or ``expert``; raises for others."""
    s = spec.strip()
    if s in ("oracle", "expert"):
        return s
    for prefix, name in (("openpi://", "openpi"), ("gr00t://", "gr00t"), ("ckpt:", "ckpt"), ("vla:", "ckpt"),
                         ("lerobot:", "lerobot")):
        if s.startswith(prefix):
            if not s[len(prefix):]:
                raise ValueError(f"policy spec {spec!r} is missing its argument after {prefix!r}")
            return name
    raise ValueError(f"unknown policy spec {spec!r}; valid: {', '.join(SCHEMES)}")


def _build(spec: str, sim, phase: str, seed: int) -> Policy:
    kind = scheme_of(spec)
    if kind == "ckpt":
        from glovla.policies.vla.policy import SmallVLAPolicy

        return SmallVLAPolicy(spec.split(":", 1)[1])
    if kind == "openpi":
        from glovla.policies.clients.openpi import OpenPIClientPolicy

        host, port = _host_port(spec, 8000)
        return OpenPIClientPolicy(host, port)
    if kind == "gr00t":
        from glovla.policies.clients.gr00t import Gr00tClientPolicy

        host, port = _host_port(spec, 5555)
        return Gr00tClientPolicy(host, port)
    if kind == "lerobot":
        from glovla.policies.clients.lerobot import LeRobotPolicy

        return LeRobotPolicy(spec.split(":", 1)[1])
    if kind == "oracle" and phase in ("grasp", "place"):
        from glovla.policies.oracle import OracleLocalPolicy

        return OracleLocalPolicy(sim, phase, seed=seed)
    if kind == "expert" and phase == "full":
        from glovla.expert import ScriptedExpert

        return ScriptedExpert(sim, seed=seed)
    need = "GloVLA's grasp/place policies" if kind == "oracle" else "FullVLA"
    raise ValueError(f"policy spec {spec!r} is only for {need}, not the {phase} policy")


def _one(spec: str, sim, phase: str, seed: int, cache: dict | None) -> Policy:
    # Privileged stand-ins hold per-episode state tied to the simulator and follow ``seed``: built
    # fresh. Checkpoints and clients are costly to load or connect and are reset per episode:
    # reused from ``cache`` when one is given (one cache per worker process).
    if scheme_of(spec) in ("oracle", "expert") or cache is None:
        return _build(spec, sim, phase, seed)
    if spec not in cache:
        cache[spec] = _build(spec, sim, phase, seed)
    return cache[spec]


def parse_spec(method: str, spec: str) -> dict[str, str]:
    """Split a ``--policy`` string into per-role specs; checks the roles and every scheme."""
    roles = ("grasp", "place") if method == "glovla" else ("full",)
    parts = [p.strip() for p in spec.split(",") if p.strip()]
    named = dict(p.split("=", 1) for p in parts if "=" in p.split(":", 1)[0])
    if named:
        bad = sorted(set(named) - set(roles))
        if bad or len(named) != len(parts):
            raise ValueError(f"policy spec {spec!r}: roles for {method} are {list(roles)}, got {parts}")
        missing = [r for r in roles if r not in named]
        if missing:
            raise ValueError(f"policy spec {spec!r}: {method} needs {list(roles)}; missing {missing}")
        out = named
    else:
        if len(parts) != 1:
            raise ValueError(f"policy spec {spec!r}: give one spec or role=spec pairs")
        (one,) = parts
        out = {r: one for r in roles}
        if method == "glovla" and scheme_of(one) == "ckpt":
            root = Path(one.split(":", 1)[1])
            if (root / "grasp").is_dir() or not (root / "config.json").is_file():
                out = {r: f"ckpt:{root / r}" for r in roles}
    for role, s in out.items():
        kind = scheme_of(s)
        if kind == "oracle" and role == "full":
            raise ValueError("'oracle' stands in for GloVLA's local policies; for FullVLA use 'expert'")
        if kind == "expert" and role != "full":
            raise ValueError("'expert' is the full-episode expert (FullVLA); for GloVLA use 'oracle'")
    return out


def make_policies(method: str, spec: str, sim, seed: int = 0, cache: dict | None = None) -> dict[str, Policy]:
    """Policies for ``method`` from ``spec`` (see the module docstring)."""
    return {role: _one(s, sim, role, seed, cache) for role, s in parse_spec(method, spec).items()}
