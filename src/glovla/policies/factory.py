"""Policy specs: the strings ``--policy`` takes, turned into policy objects.

- ``vla:PATH``      our small VLA from a checkpoint directory;
- ``oracle``        privileged scripted local policies (GloVLA only; an upper bound);
- ``expert``        the privileged scripted expert as the full policy (FullVLA only; an upper bound).

GloVLA needs a grasp and a place policy: ``grasp=vla:ck/grasp,place=vla:ck/place``, or one
``vla:DIR`` whose ``DIR/grasp`` and ``DIR/place`` are checkpoints, or ``oracle``. FullVLA needs
one: ``vla:ck/full`` or ``expert``.
"""

from __future__ import annotations

from pathlib import Path

from glovla.policies.base import Policy


def _one(spec: str, sim, phase: str, seed: int, cache: dict | None) -> Policy:
    kind, _, arg = spec.partition(":")
    if kind == "vla":
        from glovla.policies.vla.policy import SmallVLAPolicy

        if cache is None:
            return SmallVLAPolicy(arg)
        if spec not in cache:  # loading a checkpoint is the expensive part; the policy is stateless
            cache[spec] = SmallVLAPolicy(arg)
        return cache[spec]
    if kind == "oracle" and phase in ("grasp", "place"):
        from glovla.policies.oracle import OracleLocalPolicy

        return OracleLocalPolicy(sim, phase, seed=seed)
    if kind == "expert" and phase == "full":
        from glovla.expert import ScriptedExpert

        return ScriptedExpert(sim, seed=seed)
    raise ValueError(f"unknown policy spec {spec!r} for the {phase} policy; valid: 'vla:PATH', "
                     f"'oracle' (grasp/place), 'expert' (full)")


def parse_spec(method: str, spec: str) -> dict[str, str]:
    """Split a ``--policy`` string into per-role specs; checks that the roles fit the method."""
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
        return named
    if len(parts) != 1:
        raise ValueError(f"policy spec {spec!r}: give one spec or role=spec pairs")
    (one,) = parts
    if method == "glovla" and one.startswith("vla:"):
        root = Path(one[4:])
        return {r: f"vla:{root / r}" for r in roles}
    return {r: one for r in roles}


def make_policies(method: str, spec: str, sim, seed: int = 0, cache: dict | None = None) -> dict[str, Policy]:
    """Policies for ``method`` from ``spec`` (see the module docstring).

    Privileged stand-ins are built fresh (they hold per-episode state and follow ``seed``); loaded
    checkpoints are reused from ``cache`` when one is given.
    """
    return {role: _one(s, sim, role, seed, cache) for role, s in parse_spec(method, spec).items()}
