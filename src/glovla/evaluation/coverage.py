"""Eq. 12 before an evaluation: do the transport controller's handoffs lie where the local
policies were trained?

Sec. III-E: a handoff triggered by H_j (Eq. 9) happens at most epsilon_j + eta_j + ||delta_j||
from the true center c_j, where eta_j bounds the center estimate's error. The local policy was
trained on clips cut within radius r_j of c_j (Sec. III-B). If the bound exceeds r_j, the policy
can be handed states it never saw. ``glovla eval`` runs :func:`check` for GloVLA and warns, or
refuses with ``--strict``.

The radii come from the checkpoints (``train.extraction``, written by ``glovla train`` from the
clip files' ``r_o`` / ``r_b``); a remote policy or an older checkpoint has none, and is reported
as not checkable.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from glovla.control.transport import TransportConfig, coverage_bound

#: which extraction radius and which handoff offset belong to each local policy (Sec. III-B, Eq. 7)
_ROLE = {"grasp": ("r_o", "delta_o", "c_o"), "place": ("r_b", "delta_b", "c_b")}


@dataclass(frozen=True)
class Coverage:
    """Eq. 12 for one local policy. Distances in m; ``radius`` None when it is not known."""

    role: str
    bound: float  # epsilon + eta + ||delta||
    radius: float | None  # r_o or r_b of the policy's training clips
    source: str  # where the radius came from, or why it is unknown

    @property
    def covered(self) -> bool | None:
        return None if self.radius is None else self.bound <= self.radius

    def message(self) -> str:
        r_name, d_name, center = _ROLE[self.role]
        head = f"{self.role}: handoffs lie up to {self.bound:.3f} m from {center} (Eq. 12: epsilon + eta + |{d_name}|)"
        if self.radius is None:
            return f"{head}; the policy's {r_name} is unknown ({self.source}), not checked"
        verdict = "inside" if self.covered else "OUTSIDE"
        return f"{head}, {verdict} its training clips' {r_name} = {self.radius:.3f} m ({self.source})"


def extraction_radius(spec: str, role: str) -> tuple[float | None, str]:
    """The clip radius a ``ckpt:`` policy was trained with, and where it came from."""
    from glovla.policies.factory import scheme_of

    if scheme_of(spec) != "ckpt":
        return None, f"{spec.split(':', 1)[0]} policy"
    from glovla.policies.vla.checkpoint import read_config

    path = Path(spec.split(":", 1)[1])
    ext = (read_config(path).get("train") or {}).get("extraction")
    r_name = _ROLE[role][0]
    if not ext or ext.get(r_name) is None:
        return None, f"{path} records no extraction radii"
    if ext.get("phase") not in (None, role):
        return None, f"{path} was trained on {ext.get('phase')} clips, not {role} clips"
    return float(ext[r_name]), str(path)


def check(policies: dict[str, str], transport: TransportConfig, eta: float = 0.0) -> list[Coverage]:
    """Eq. 12 for GloVLA's ``{"grasp": spec, "place": spec}`` under ``transport``.

    Args:
        policies: per-role specs (``glovla.policies.factory.parse_spec("glovla", ...)``).
        transport: the transport config of the evaluation (epsilon, delta_o, delta_b).
        eta: bound on the center estimate's error, m (0 in the simulator, whose centers are exact).
    """
    if eta < 0:
        raise ValueError(f"eta must be >= 0 m, got {eta}")
    out = []
    for role in ("grasp", "place"):
        delta = transport.delta_o() if role == "grasp" else transport.delta_b()
        radius, source = extraction_radius(policies[role], role)
        out.append(Coverage(role, coverage_bound(transport.epsilon, eta, delta), radius, source))
    return out
