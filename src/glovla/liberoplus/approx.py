"""The LIBERO-Plus axes we can only approximate: light, background and layout-add, with LIBERO's own assets.

LIBERO-Plus's light scenes, its floor and wall textures and its new objects live in an asset
archive that cannot be downloaded here. These stand-ins keep each axis's *kind* of change and use
what LIBERO ships; they are labelled approximate everywhere they are reported (``≈`` in Table IV)
and never mixed with the exact axes. Every draw is seeded by the variant's name, so a variant is
the same scene in every build.

- **light** (``_light_N``): the two scene lights and the headlight get one intensity scale
  (log-uniform in :data:`LIGHT` ``scale``), one colour (per-channel gains, mean 1), a turn of the
  light directions (up to ``tilt_deg``) and, with probability ``shadow_p``, cast shadows. Both
  cameras see it, as upstream. The ranges are ours: upstream's values are in its scene XMLs; a
  third-party measurement of its light frames reports a mean brightness of x0.71 the nominal
  scene's, and the scale range's geometric mean is x0.67.
- **background** (``_table_N`` / ``_tb_N``): the floor texture (``_table_``), or the floor and
  the wall textures (``_tb_``), replaced by one of LIBERO's own (:data:`FLOOR_TEXTURES`,
  :data:`WALL_TEXTURES`), resampled to the built texture's size and uploaded to the renderer.
- **layout-add** (``_add_N``): LIBERO-Plus's BDDL adds 1-5 objects from its new pool, and its
  state places them; each new object is replaced by one of the LIBERO-Object grocery items that
  is not already in the scene (:func:`substitutes`), standing where the shipped state puts a new
  one (its x, y and yaw), on the floor at the substitute's own resting height. LIBERO keeps one
  entry per category, so when a substitute category repeats its instances share a line and come
  together in the model's object order; the shipped poses are taken in that order.
"""

from __future__ import annotations

import math
import re
import zlib
from types import MappingProxyType

import numpy as np

from glovla.geometry import Rotation

#: Light ranges (ours; see the module docstring).
LIGHT = MappingProxyType({
    "scale": (0.3, 1.5),  # intensity factor on diffuse, specular and ambient, log-uniform
    "tint": 0.2,  # per-channel gain in 1 +- tint, then normalized to mean 1
    "tilt_deg": 40.0,  # turn of every light's direction about one random horizontal axis
    "shadow_p": 0.5,  # probability that the scene lights cast shadows
})

#: LIBERO's own floor textures (its floor styles and the other floor images it ships), without
#: the LIBERO-Object floor's own (``tile_grigia_caldera_porcelain_floor.png``).
FLOOR_TEXTURES = (
    "dark_floor_texture.png", "rustic_floor.png", "light-gray-floor-tile.png", "white_marble_floor.png",
    "seamless_wood_planks_floor.png", "brown_ceramic_tile.png", "gray_ceramic_tile.png", "gray_floor.png",
    "light_floor.png", "marble_floor.png", "dapper_gray_floor.png", "grigia_caldera_porcelain_floor.png",
)
#: LIBERO's own wall textures, without the LIBERO-Object wall's (``smooth_light_gray_plaster.png``).
WALL_TEXTURES = (
    "light_blue_wall.png", "dark_blue_wall.png", "dark_gray_plaster.png", "gray_plaster.png",
    "dark_green_plaster_wall.png", "light-gray-plaster.png", "ceramic.png", "white_wall.png",
    "yellow_linen_wall_texture.png", "cream-plaster.png", "meeka-beige-plaster.png", "stucco_wall.png",
    "gray_wall.png",
)
#: The floor arena's texture names in the built model (LIBERO's ``libero_floor_base_style.xml``).
FLOOR_TEXTURE_NAME, WALL_TEXTURE_NAME = "texplane", "tex-wall"

#: LIBERO-Object's grocery items: the substitutes for LIBERO-Plus's new objects, in this order of preference.
GROCERIES = ("alphabet_soup", "cream_cheese", "salad_dressing", "bbq_sauce", "ketchup", "tomato_sauce",
             "butter", "milk", "chocolate_pudding", "orange_juice")

#: one ``:objects`` line: one or more names, then `` - `` and their category (BDDL allows several names)
_OBJECT_LINE = re.compile(r"^\s*((?:[A-Za-z0-9_]+\s+)+)-\s+([A-Za-z0-9_]+)\s*$")


def object_lines(text: str) -> list[tuple[list[str], str]]:
    """``[(names, category)]`` of a BDDL's ``:objects`` block."""
    out = []
    for line in _objects_block(text):
        m = _OBJECT_LINE.match(line)
        if m:
            out.append((m.group(1).split(), m.group(2)))
    return out


def variant_rng(name: str, stream: int) -> np.random.Generator:
    """The generator of one variant's draws (``stream`` separates independent draws)."""
    return np.random.default_rng([zlib.crc32(name.encode()), stream])


# ---------------------------------------------------------------------------------------- light
def sample_light(name: str) -> dict:
    """Variant ``name``'s light change: ``scale``, ``color`` (3,), ``tilt_axis`` (3,), ``tilt_rad``, ``shadows``."""
    rng = variant_rng(name, 1)
    lo, hi = LIGHT["scale"]
    gains = 1.0 + LIGHT["tint"] * rng.uniform(-1, 1, 3)
    angle = rng.uniform(0, 2 * math.pi)
    return {
        "scale": float(math.exp(rng.uniform(math.log(lo), math.log(hi)))),
        "color": gains / gains.mean(),
        "tilt_axis": np.array([math.cos(angle), math.sin(angle), 0.0]),
        "tilt_rad": math.radians(float(rng.uniform(0, LIGHT["tilt_deg"]))),
        "shadows": bool(rng.random() < LIGHT["shadow_p"]),
    }


def remember_light(raw) -> dict:
    """The model's light values that :func:`apply_light` starts from."""
    hl = raw.vis.headlight
    return {"diffuse": raw.light_diffuse.copy(), "ambient": raw.light_ambient.copy(),
            "specular": raw.light_specular.copy(), "dir": raw.light_dir.copy(),
            "castshadow": raw.light_castshadow.copy(),
            "headlight": (hl.ambient.copy(), hl.diffuse.copy(), hl.specular.copy())}


def apply_light(raw, orig: dict, light: dict) -> None:
    """Write ``light`` (from :func:`sample_light`) into the raw model, from ``orig`` (idempotent)."""
    s, col = light["scale"], light["color"]
    raw.light_diffuse[:] = orig["diffuse"] * s * col
    raw.light_ambient[:] = orig["ambient"] * s * col
    raw.light_specular[:] = orig["specular"] * s
    raw.light_castshadow[:] = light["shadows"]
    turn = Rotation.from_axis_angle(light["tilt_axis"], light["tilt_rad"])
    d = turn.apply(orig["dir"])
    raw.light_dir[:] = d / np.linalg.norm(d, axis=1, keepdims=True)
    hl = raw.vis.headlight
    hl.ambient[:] = orig["headlight"][0] * s * col
    hl.diffuse[:] = orig["headlight"][1] * s * col
    hl.specular[:] = orig["headlight"][2] * s


# ----------------------------------------------------------------------------------- background
def pick_background(name: str, kind: str) -> dict[str, str]:
    """``{model texture name: LIBERO texture file}`` for a ``table`` (floor) or ``tb`` (floor + wall) variant."""
    if kind not in ("table", "tb"):
        raise ValueError(f"background kind must be 'table' or 'tb', got {kind!r}")
    rng = variant_rng(name, 2)
    out = {FLOOR_TEXTURE_NAME: FLOOR_TEXTURES[int(rng.integers(len(FLOOR_TEXTURES)))]}
    if kind == "tb":
        out[WALL_TEXTURE_NAME] = WALL_TEXTURES[int(rng.integers(len(WALL_TEXTURES)))]
    return out


def texture_pixels(path, width: int, height: int) -> np.ndarray:
    """An image file as a (height, width, 3) uint8 texture (bilinear resampling)."""
    from PIL import Image

    with Image.open(path) as im:
        return np.asarray(im.convert("RGB").resize((width, height), Image.Resampling.BILINEAR))


def replace_textures(raw, render_context, textures: dict[str, np.ndarray]) -> None:
    """Overwrite 2D textures of the model by name with (H, W, 3) uint8 images of their size, and
    upload them to ``render_context`` (robosuite's ``MjRenderContext``; ``None``: model only)."""
    import mujoco

    for name, img in textures.items():
        tid = mujoco.mj_name2id(raw, mujoco.mjtObj.mjOBJ_TEXTURE, name)
        if tid < 0:
            raise KeyError(f"the model has no texture {name!r}")
        w, h, c = int(raw.tex_width[tid]), int(raw.tex_height[tid]), int(raw.tex_nchannel[tid])
        if img.shape != (h, w, 3) or c != 3:
            raise ValueError(f"texture {name!r} is {h}x{w}x{c}; got an image of shape {img.shape}")
        adr = int(raw.tex_adr[tid])
        raw.tex_data[adr:adr + w * h * c] = img.reshape(-1)
        if render_context is not None:
            render_context.gl_ctx.make_current()
            mujoco.mjr_uploadTexture(raw, render_context.con, tid)


# ----------------------------------------------------------------------------------- layout-add
def substitutes(bddl_text: str, base_objects: list[str]) -> dict[str, str]:
    """``{new object category: LIBERO substitute category}`` for an add-variant's BDDL.

    ``base_objects``: the categories the base task's scene already has. Substitutes are the
    grocery items not in that scene, in :data:`GROCERIES` order, one per new category (cycling
    when there are more new categories than free items).
    """
    known = set(GROCERIES) | {"basket", "floor"}
    new = []
    for _names, cat in object_lines(bddl_text):
        if cat not in known and cat not in new:
            new.append(cat)
    free = [g for g in GROCERIES if g not in base_objects]
    if new and not free:
        raise ValueError("no grocery item is free to stand in for the new objects")
    return {cat: free[i % len(free)] for i, cat in enumerate(new)}


#: a BDDL's ``:objects`` block; group 1 is its lines
_OBJECTS_BLOCK = re.compile(r"\(:objects\s*\n(.*?)\n\s*\)", re.S)


def _objects_block(text: str) -> list[str]:
    m = _OBJECTS_BLOCK.search(text)
    return m.group(1).splitlines() if m else []


def substitute_bddl(text: str, subs: dict[str, str], taken: dict[str, int]) -> tuple[str, dict[str, str]]:
    """The BDDL with each new object declared as its substitute, and ``{old name: new name}``.

    New names continue LIBERO's numbering per category (``ketchup_2`` when the scene has
    ``ketchup_1``); ``taken`` holds each category's highest number in use (updated).
    """
    names: dict[str, str] = {}
    for olds, old_cat in object_lines(text):
        if old_cat in subs:
            cat = subs[old_cat]
            for old in olds:
                taken[cat] = taken.get(cat, 0) + 1
                names[old] = f"{cat}_{taken[cat]}"
    out = text
    for old, new in sorted(names.items(), key=lambda kv: -len(kv[0])):  # longest first: no prefix clashes
        out = re.sub(rf"\b{re.escape(old)}\b", new, out)
    # LIBERO keeps one entry per category: every instance of a category goes on one line (at the
    # category's first line), or a later line would replace the earlier one's objects
    merged: dict[str, list[str]] = {}
    for olds, cat in object_lines(out):
        merged.setdefault(subs.get(cat, cat), []).extend(olds)
    block = "\n".join(f"    {' '.join(n)} - {cat}" for cat, n in merged.items())
    m = _OBJECTS_BLOCK.search(out)
    out = out[:m.start(1)] + block + out[m.end(1):]
    return out, names


def yaw_of(quat_wxyz) -> float:
    """Heading of a (w, x, y, z) quaternion about world z, rad."""
    return Rotation.from_wxyz(quat_wxyz).yaw()
