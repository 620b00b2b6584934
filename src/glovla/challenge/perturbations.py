"""The five LIBERO-Challenge perturbations (Sec. IV-A), their severity levels and the scene spec.

A perturbation is ``{"type": ..., "severity": 1..5}`` plus, for some types, a few options
(:data:`OPTIONS`). What a severity level means is one table, :data:`LEVELS`: every number that
turns "clutter at severity 3" into objects, metres and degrees is there and nowhere else.

A scene spec is one JSON file (see ``glovla/challenge/scenes/``)::

    {"id": "clutter-3", "difficulty": "easy", "seed": 1103,
     "perturbations": [{"type": "clutter", "severity": 3}],
     "description": "..."}

:func:`parse_scene` validates such a dict and fails with a message that names the scene and the
offending field.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

from glovla.errors import UserError

#: Perturbation types, in the paper's order (Fig. 3).
TYPES = ("clutter", "distraction", "illumination", "visual_shift", "obstruction")

#: One-letter names of the types, for captions: ``C3 I4d`` = clutter 3, dark illumination 4.
ABBREVIATIONS: Mapping[str, str] = MappingProxyType(
    {"clutter": "C", "distraction": "D", "illumination": "I", "visual_shift": "V", "obstruction": "O"}
)

#: Scene difficulties and how many perturbation types a scene of each combines (Sec. IV-A).
DIFFICULTIES: Mapping[str, tuple[int, int]] = MappingProxyType(
    {"easy": (1, 1), "medium": (2, 3), "hard": (4, 5)}
)

SEVERITY_RANGE = (1, 5)

#: Severity level -> concrete parameters, per perturbation type. Units: counts, metres, degrees;
#: ``scale`` is a light-intensity factor, ``tint`` the largest per-channel colour change (0..1).
LEVELS: Mapping[str, Mapping[int, Mapping[str, float]]] = MappingProxyType({
    # Out-of-distribution objects on the floor around the workspace.
    "clutter": {
        1: {"count": 2}, 2: {"count": 3}, 3: {"count": 4}, 4: {"count": 5}, 5: {"count": 6},
    },
    # Look-alikes of the target (same shape or category, other colour) placed near it;
    # ``near`` is the largest distance between their centre and the target's, m.
    "distraction": {
        1: {"count": 1, "near": 0.18}, 2: {"count": 1, "near": 0.15}, 3: {"count": 2, "near": 0.15},
        4: {"count": 2, "near": 0.13}, 5: {"count": 3, "near": 0.13},
    },
    # Light intensity (darker or brighter), colour and direction.
    "illumination": {
        1: {"dark_scale": 0.65, "bright_scale": 1.35, "tint": 0.10, "tilt_deg": 10.0},
        2: {"dark_scale": 0.52, "bright_scale": 1.60, "tint": 0.18, "tilt_deg": 18.0},
        3: {"dark_scale": 0.42, "bright_scale": 1.85, "tint": 0.26, "tilt_deg": 26.0},
        4: {"dark_scale": 0.34, "bright_scale": 2.10, "tint": 0.34, "tilt_deg": 34.0},
        5: {"dark_scale": 0.27, "bright_scale": 2.40, "tint": 0.42, "tilt_deg": 42.0},
    },
    # Agentview camera pose and field of view; floor and wall appearance.
    # ``retexture`` swaps the floor and wall textures for other textures of the scene (0/1).
    "visual_shift": {
        1: {"cam_shift": 0.02, "cam_rot_deg": 1.5, "fov_deg": 2.0, "tint": 0.10, "retexture": 0},
        2: {"cam_shift": 0.04, "cam_rot_deg": 3.0, "fov_deg": 4.0, "tint": 0.18, "retexture": 0},
        3: {"cam_shift": 0.06, "cam_rot_deg": 4.5, "fov_deg": 6.0, "tint": 0.26, "retexture": 1},
        4: {"cam_shift": 0.08, "cam_rot_deg": 6.0, "fov_deg": 8.0, "tint": 0.34, "retexture": 1},
        5: {"cam_shift": 0.10, "cam_rot_deg": 7.5, "fov_deg": 10.0, "tint": 0.42, "retexture": 1},
    },
    # One obstacle on the straight path from the gripper's start to the target; severity is its
    # height, in the band (min_height, max_height] m. Capped so that an approach at the start
    # height clears it. (Two obstacles do not fit in that corridor beside the task's objects.)
    "obstruction": {
        1: {"count": 1, "min_height": 0.00, "max_height": 0.045},
        2: {"count": 1, "min_height": 0.045, "max_height": 0.06},
        3: {"count": 1, "min_height": 0.06, "max_height": 0.09},
        4: {"count": 1, "min_height": 0.09, "max_height": 0.11},
        5: {"count": 1, "min_height": 0.11, "max_height": 0.14},
    },
})

#: Options a perturbation may carry besides its severity: name -> allowed values.
OPTIONS: Mapping[str, Mapping[str, tuple]] = MappingProxyType({
    "clutter": {},
    "distraction": {},
    "illumination": {"mode": ("dark", "bright")},
    "visual_shift": {},
    "obstruction": {},
})


class SceneSpecError(UserError, ValueError):
    """A scene spec that cannot be used; the message names the scene and the field."""


class SceneBuildError(UserError, RuntimeError):
    """A scene that cannot be built for a task or an init state (e.g. no collision-free pose)."""


@dataclass(frozen=True)
class Perturbation:
    """One perturbation of a scene.

    Attributes:
        type: one of :data:`TYPES`.
        severity: 1 (mild) .. 5 (strong); its meaning is ``LEVELS[type][severity]``.
        options: extra choices (:data:`OPTIONS`), e.g. ``{"mode": "dark"}`` for illumination.
    """

    type: str
    severity: int
    options: Mapping[str, Any] = field(default_factory=dict)

    @property
    def params(self) -> Mapping[str, float]:
        """The concrete parameters of this severity level (from :data:`LEVELS`)."""
        return LEVELS[self.type][self.severity]

    @property
    def short(self) -> str:
        """``C3`` for clutter 3, ``I4d`` for dark illumination 4 (captions, plot labels)."""
        mode = self.options.get("mode", "")
        return f"{ABBREVIATIONS[self.type]}{self.severity}{mode[:1]}"

    def to_dict(self) -> dict:
        d = {"type": self.type, "severity": self.severity}
        d.update(self.options)
        return d


@dataclass(frozen=True)
class SceneSpec:
    """One LIBERO-Challenge scene; it applies to each of the 10 LIBERO-Object tasks.

    Attributes:
        id: e.g. ``clutter-3`` or ``hard-07``.
        difficulty: ``easy``, ``medium`` or ``hard``.
        seed: seeds every random choice of the scene (objects, poses, light, camera).
        perturbations: one per type at most, in the file's order.
        description: one line for people.
    """

    id: str
    difficulty: str
    seed: int
    perturbations: tuple[Perturbation, ...]
    description: str = ""

    @property
    def types(self) -> tuple[str, ...]:
        return tuple(p.type for p in self.perturbations)

    def get(self, type_: str) -> Perturbation | None:
        """The perturbation of ``type_`` in this scene, or ``None``."""
        for p in self.perturbations:
            if p.type == type_:
                return p
        return None

    def to_dict(self) -> dict:
        return {
            "id": self.id,
            "difficulty": self.difficulty,
            "seed": self.seed,
            "perturbations": [p.to_dict() for p in self.perturbations],
            "description": self.description,
        }


_SCENE_KEYS = {"id", "difficulty", "seed", "perturbations", "description"}


def parse_perturbation(d: Any, where: str) -> Perturbation:
    """Validate one perturbation dict; ``where`` prefixes error messages."""
    if not isinstance(d, Mapping):
        raise SceneSpecError(f"{where}: a perturbation must be an object, got {type(d).__name__}")
    for key in ("type", "severity"):
        if key not in d:
            raise SceneSpecError(f"{where}: missing field {key!r}")
    kind = d["type"]
    if kind not in TYPES:
        raise SceneSpecError(f"{where}: unknown perturbation {kind!r}; valid: {list(TYPES)}")
    sev = d["severity"]
    lo, hi = SEVERITY_RANGE
    if isinstance(sev, bool) or not isinstance(sev, int) or not lo <= sev <= hi:
        raise SceneSpecError(f"{where}: {kind} severity must be an integer in [{lo}, {hi}], got {sev!r}")
    options = {k: v for k, v in d.items() if k not in ("type", "severity")}
    allowed = OPTIONS[kind]
    for k, v in options.items():
        if k not in allowed:
            raise SceneSpecError(
                f"{where}: {kind} has no option {k!r}; valid options: {sorted(allowed) or 'none'}"
            )
        if v not in allowed[k]:
            raise SceneSpecError(f"{where}: {kind} option {k!r} must be one of {list(allowed[k])}, got {v!r}")
    return Perturbation(kind, sev, MappingProxyType(dict(options)))


def parse_scene(d: Any, source: str = "<scene>") -> SceneSpec:
    """Validate a scene dict (as loaded from JSON) and return its :class:`SceneSpec`.

    Raises:
        SceneSpecError: unknown or missing field, unknown perturbation, severity out of range,
            a perturbation type given twice, or a count of types that does not fit the difficulty.
    """
    if not isinstance(d, Mapping):
        raise SceneSpecError(f"{source}: a scene must be a JSON object, got {type(d).__name__}")
    sid = d.get("id", "?")
    where = f"{source} (scene {sid!r})"
    unknown = sorted(set(d) - _SCENE_KEYS)
    if unknown:
        raise SceneSpecError(f"{where}: unknown field(s) {unknown}; valid: {sorted(_SCENE_KEYS)}")
    for key in ("id", "difficulty", "seed", "perturbations"):
        if key not in d:
            raise SceneSpecError(f"{where}: missing field {key!r}")
    if not isinstance(d["id"], str) or not d["id"] or d["id"] != d["id"].strip().lower():
        raise SceneSpecError(f"{where}: id must be a non-empty lower-case string")
    if d["difficulty"] not in DIFFICULTIES:
        raise SceneSpecError(f"{where}: difficulty must be one of {list(DIFFICULTIES)}, got {d['difficulty']!r}")
    seed = d["seed"]
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise SceneSpecError(f"{where}: seed must be a non-negative integer, got {seed!r}")
    raw = d["perturbations"]
    if not isinstance(raw, list) or not raw:
        raise SceneSpecError(f"{where}: perturbations must be a non-empty list")
    perts = tuple(parse_perturbation(p, f"{where}, perturbation {i}") for i, p in enumerate(raw))
    kinds = [p.type for p in perts]
    dup = sorted({k for k in kinds if kinds.count(k) > 1})
    if dup:
        raise SceneSpecError(f"{where}: perturbation type(s) given twice: {dup}")
    lo, hi = DIFFICULTIES[d["difficulty"]]
    if not lo <= len(perts) <= hi:
        raise SceneSpecError(
            f"{where}: a {d['difficulty']} scene combines {lo}..{hi} perturbation types, got {len(perts)}"
        )
    desc = d.get("description", "")
    if not isinstance(desc, str):
        raise SceneSpecError(f"{where}: description must be a string")
    return SceneSpec(d["id"], d["difficulty"], int(seed), perts, desc)
