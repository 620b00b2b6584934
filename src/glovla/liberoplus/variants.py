"""LIBERO-Plus variant names: what each one perturbs, parsed from the name alone.

A LIBERO-Plus variant is named after its base LIBERO task plus a suffix that encodes the
perturbation (the benchmark's own files and task list use these names; nothing else describes
them). For the object suite the suffixes are:

| axis (LIBERO-Plus category) | suffix | parameters |
| --- | --- | --- |
| camera (Camera Viewpoints) | ``_view_A_E_S_Y_P_initstate_0`` (view not all neutral) | A, E deg; S %; Y, P deg |
| robot_init (Robot Initial States) | ``_view_0_0_100_0_0_initstate_N``, N >= 1 | arm pose N of the robot model table |
| language (Language Instructions) | ``_language_K_view_0_0_100_0_0_initstate_0`` | rewritten instruction K |
| noise (Sensor Noise) | ``_view_0_0_100_0_0_initstate_0_noise_N`` | corruption id N (1..50) |
| light (Light Conditions) | ``_light_N`` | light scene N |
| background (Background Textures) | ``_table_N`` / ``_tb_N`` | table texture N / table + background N |
| layout (Objects Layout) | ``_levelL_sampleS`` / ``_add_N`` | regions moved, level L / N added objects |

This split reproduces LIBERO-Plus's own ``task_classification.json`` category for each of the
2518 object-suite variants (checked once against the benchmark's repository; the PyPI data wheel
does not ship that file).
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from types import MappingProxyType

from glovla.errors import UnknownNameError

#: The seven axes, in the order of the paper's Table IV, with LIBERO-Plus's category name and
#: whether we reproduce it exactly (same parameters, same assets) or approximately (the assets
#: live only in an archive that cannot be downloaded here; see :mod:`glovla.liberoplus`).
AXES = MappingProxyType({
    "camera": ("Camera Viewpoints", "exact"),
    "robot_init": ("Robot Initial States", "exact"),
    "language": ("Language Instructions", "exact"),
    "light": ("Light Conditions", "approximate"),
    "background": ("Background Textures", "approximate"),
    "noise": ("Sensor Noise", "exact"),
    "layout": ("Objects Layout", "exact: level / approximate: add"),
})

#: The view of an unperturbed camera: azimuth 0, elevation 0, distance 100 %, no extra turn.
NEUTRAL_VIEW = (0, 0, 100, 0, 0)

_VIEW = re.compile(r"^(?P<base>.+?)(?:_language_(?P<lang>\d+))?_view_(?P<view>-?\d+(?:_-?\d+){4})"
                   r"_initstate_(?P<robot>\d+)(?:_noise_(?P<noise>\d+))?$")
_OTHER = re.compile(r"^(?P<base>.+?)_(?:(?P<kind>light|add|table|tb)_(?P<n>\d+)"
                    r"|level(?P<level>\d+)_sample(?P<sample>\d+))$")


class VariantNameError(UnknownNameError):
    """A name that is not a LIBERO-Plus variant name (the message says what was expected)."""


@dataclass(frozen=True)
class CameraView:
    """The agentview's perturbation, in LIBERO-Plus's own parameters.

    Attributes:
        azimuth_deg: turn of the camera about the world z axis (position and orientation).
        elevation_deg: turn about the y-parallel axis through (0, 0, 0.8) m, before the azimuth.
        distance_pct: distance from the pivot (0, 0, 0.8) m, % of the original.
        yaw_deg: extra turn of the orientation only, about world z.
        pitch_deg: extra turn of the orientation only, about world y.
    """

    azimuth_deg: int = 0
    elevation_deg: int = 0
    distance_pct: int = 100
    yaw_deg: int = 0
    pitch_deg: int = 0

    @property
    def neutral(self) -> bool:
        return (self.azimuth_deg, self.elevation_deg, self.distance_pct, self.yaw_deg, self.pitch_deg) == NEUTRAL_VIEW


@dataclass(frozen=True)
class Variant:
    """One parsed LIBERO-Plus variant.

    Attributes:
        name: the variant's full name (its id here, as in LIBERO-Plus).
        base: the base LIBERO task name (BDDL stem), e.g. ``pick_up_the_butter_and_place_it_in_the_basket``.
        axis: a key of :data:`AXES`.
        camera: the agentview perturbation (neutral unless ``axis == "camera"``).
        robot_init: arm pose number (0 = the default pose).
        language: rewritten-instruction number (0 = the task's own instruction).
        noise: corruption id (0 = none; see :mod:`glovla.liberoplus.noise`).
        light, background, added: the number N of ``_light_N``, ``_table_N`` / ``_tb_N``, ``_add_N`` (0 = none).
        background_kind: ``table`` or ``tb`` for the background axis, else ``""``.
        level, sample: the ``_levelL_sampleS`` layout file (0 = none).
    """

    name: str
    base: str
    axis: str
    camera: CameraView = field(default_factory=CameraView)
    robot_init: int = 0
    language: int = 0
    noise: int = 0
    light: int = 0
    background: int = 0
    background_kind: str = ""
    added: int = 0
    level: int = 0
    sample: int = 0

    @property
    def exact(self) -> bool:
        """Whether this variant is reproduced exactly (see :data:`AXES`)."""
        return self.axis in ("camera", "robot_init", "language", "noise") or (self.axis == "layout" and self.level > 0)

    @property
    def has_own_bddl(self) -> bool:
        """Whether its BDDL differs from the base task's in what LIBERO reads: a rewritten
        instruction or other objects and regions (light and background files differ only in a
        problem name that points at LIBERO-Plus's scene XMLs; the base task's BDDL is used)."""
        return self.axis in ("language", "layout")

    @property
    def has_own_state(self) -> bool:
        """Whether it starts from a state of its own (layout files) rather than the base task's init state 0."""
        return self.axis == "layout"

    @property
    def bddl_stem(self) -> str:
        """Stem of the BDDL file LIBERO-Plus loads for it."""
        if self.axis == "language":
            return f"{self.base}_language_{self.language}"
        if self.has_own_bddl:
            return self.name
        return self.base


def parse_variant(name: str) -> Variant:
    """Parse a LIBERO-Plus variant name (see the module docstring's table).

    Raises:
        VariantNameError: for a name that fits none of the patterns, or fits one with values that
            make no sense (a view of only neutral values under a noise id 0, an initstate and a
            camera change at once).
    """
    if not isinstance(name, str) or not name:
        raise VariantNameError(f"a LIBERO-Plus variant name must be a non-empty string, got {name!r}")
    m = _VIEW.match(name)
    if m:
        view = CameraView(*(int(v) for v in m["view"].split("_")))
        robot, lang = int(m["robot"]), int(m["lang"] or 0)
        noise = int(m["noise"] or 0)
        kinds = [k for k, on in (("camera", not view.neutral), ("robot_init", robot > 0),
                                 ("language", lang > 0), ("noise", noise > 0)) if on]
        if len(kinds) != 1:
            raise VariantNameError(
                f"{name!r}: a LIBERO-Plus variant perturbs exactly one axis, this name gives "
                f"{kinds or 'none'} (camera view {m['view']}, initstate {robot}, language {lang}, noise {noise})")
        return Variant(name=name, base=m["base"], axis=kinds[0], camera=view, robot_init=robot,
                       language=lang, noise=noise)
    m = _OTHER.match(name)
    if m:
        if m["level"] is not None:
            return Variant(name=name, base=m["base"], axis="layout", level=int(m["level"]), sample=int(m["sample"]))
        n, kind = int(m["n"]), m["kind"]
        if kind == "light":
            return Variant(name=name, base=m["base"], axis="light", light=n)
        if kind == "add":
            return Variant(name=name, base=m["base"], axis="layout", added=n)
        return Variant(name=name, base=m["base"], axis="background", background=n, background_kind=kind)
    raise VariantNameError(
        f"{name!r} is not a LIBERO-Plus variant name: expected TASK_view_A_E_S_Y_P_initstate_N[_noise_N], "
        f"TASK_language_K_view_..., TASK_light_N, TASK_table_N, TASK_tb_N, TASK_add_N or TASK_levelL_sampleS")
