"""Appearance randomization of the simulator for training demos (a labelled variant).

Not part of the main comparison, which trains on demos of the standard scene. This is the
"randomize the simulator itself during demo generation" lever: a separate generator with its own
ranges, which never uses the LIBERO-Challenge scene generator, its level table, its asset lists
or its scene files. It changes only how the scene looks, never its physics, so a demo recorded
in a randomized scene follows the same trajectory as the standard scene's demo of the same
seed; only its pixels differ.

Per episode, from a generator seeded by (``seed``, the episode's init state), independently:

| part | what changes | range (``RandomizationConfig`` defaults) |
| --- | --- | --- |
| floor, walls | procedural textures in place of theirs (see :func:`procedural_texture`) | p 0.8 each |
| floor, walls | material colour gain per channel | 1 +- 0.3 |
| lights | intensity (all lights, headlight included) and a colour gain | x0.5-1.6 (log-uniform); 1 +- 0.15 |
| lights | direction turned by up to | 25 deg |
| agentview camera | position and orientation jitter | +-0.02 m per axis; up to 2 deg |

The materials are found from the model (geoms named ``floor`` and ``wall*``), not from a list.
Use: ``glovla demos generate --randomize`` (defaults) or ``--randomize p_floor=1 light=0.3,2``;
the file's ``randomization`` attribute records the full config. ``RandomizedScene`` is a
:class:`~glovla.sim.scene.SceneBuilder`: ``sim.reset(task, i, scene=RandomizedScene(cfg))``.
"""

from __future__ import annotations

import dataclasses
import json
import math
import zlib
from dataclasses import dataclass

import numpy as np

from glovla.errors import InvalidValueError


@dataclass(frozen=True)
class RandomizationConfig:
    """Ranges of the appearance randomization (see the module table).

    Attributes:
        seed: base seed; an episode's look depends only on (seed, its init state).
        p_floor: probability of a procedural floor texture per episode.
        p_walls: probability of procedural wall textures per episode.
        tint: material colour gain per channel, 1 +- tint.
        light: light intensity scale range (log-uniform).
        light_tint: light colour gain per channel, 1 +- light_tint.
        light_turn_deg: largest turn of each light's direction, deg.
        camera_shift_m: agentview camera position jitter per axis, m.
        camera_turn_deg: largest agentview camera rotation, deg.
    """

    seed: int = 0
    p_floor: float = 0.8
    p_walls: float = 0.8
    tint: float = 0.3
    light: tuple[float, float] = (0.5, 1.6)
    light_tint: float = 0.15
    light_turn_deg: float = 25.0
    camera_shift_m: float = 0.02
    camera_turn_deg: float = 2.0

    def __post_init__(self):
        for name in ("p_floor", "p_walls"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and 0.0 <= v <= 1.0):
                raise InvalidValueError(f"RandomizationConfig.{name} must be a probability in [0, 1], got {v!r}")
        for name in ("tint", "light_tint"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and 0.0 <= v < 1.0):
                raise InvalidValueError(f"RandomizationConfig.{name} must be in [0, 1), got {v!r}")
        for name in ("light_turn_deg", "camera_shift_m", "camera_turn_deg"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0.0):
                raise InvalidValueError(f"RandomizationConfig.{name} must be finite and >= 0, got {v!r}")
        lo, hi = self.light
        if not (0.0 < lo <= hi and math.isfinite(hi)):
            raise InvalidValueError(f"RandomizationConfig.light must be (low, high) with 0 < low <= high, "
                                    f"got {self.light!r}")

    def to_json(self) -> str:
        return json.dumps(dataclasses.asdict(self), sort_keys=True)


def config_from_overrides(overrides: dict | None) -> RandomizationConfig:
    """A :class:`RandomizationConfig` from ``NAME=VALUE`` overrides (values already parsed)."""
    overrides = dict(overrides or {})
    fields = {f.name for f in dataclasses.fields(RandomizationConfig)}
    unknown = sorted(set(overrides) - fields)
    if unknown:
        raise InvalidValueError(f"unknown randomization field(s) {unknown}; valid: {sorted(fields)}")
    if "light" in overrides:
        overrides["light"] = tuple(float(x) for x in overrides["light"])
    return RandomizationConfig(**overrides)


# ---------------------------------------------------------------------------------- textures
def procedural_texture(height: int, width: int, rng: np.random.Generator) -> np.ndarray:
    """One random texture, (height, width, 3) uint8: smooth value noise, stripes or checkers in
    two random colours, with a little grain. Drawn at <= 128 px and repeated up to the size."""
    h, w = min(height, 128), min(width, 128)
    yy, xx = np.mgrid[0:h, 0:w] / max(h, w)
    kind = rng.integers(3)
    if kind == 0:  # value noise: a random 2..8 cell grid, bilinearly upsampled
        cells = int(rng.integers(2, 9))
        grid = rng.random((cells + 1, cells + 1))
        gy, gx = yy * cells, xx * cells
        y0, x0 = np.floor(gy).astype(int), np.floor(gx).astype(int)
        fy, fx = gy - y0, gx - x0
        y1, x1 = np.minimum(y0 + 1, cells), np.minimum(x0 + 1, cells)
        v = (grid[y0, x0] * (1 - fy) * (1 - fx) + grid[y1, x0] * fy * (1 - fx)
             + grid[y0, x1] * (1 - fy) * fx + grid[y1, x1] * fy * fx)
    elif kind == 1:  # stripes at a random angle and frequency
        angle, freq = rng.uniform(0, math.pi), rng.uniform(3, 20)
        v = 0.5 + 0.5 * np.sin(2 * math.pi * freq * (xx * math.cos(angle) + yy * math.sin(angle)))
    else:  # checkers of a random cell count
        n = int(rng.integers(2, 16))
        v = ((np.floor(yy * n) + np.floor(xx * n)) % 2).astype(float)
    a, b = rng.random(3), rng.random(3)
    img = a[None, None, :] * (1 - v[..., None]) + b[None, None, :] * v[..., None]
    img = np.clip(img + rng.normal(0.0, 0.03, img.shape), 0.0, 1.0)
    reps = (math.ceil(height / h), math.ceil(width / w), 1)
    return (np.tile(img, reps)[:height, :width] * 255).astype(np.uint8)


def _turn(vec, axis, angle):
    """``vec`` (3,) turned about the unit ``axis`` by ``angle`` rad (Rodrigues)."""
    k = axis / np.linalg.norm(axis)
    return vec * math.cos(angle) + np.cross(k, vec) * math.sin(angle) + k * (k @ vec) * (1 - math.cos(angle))


def _random_axis(rng):
    v = rng.normal(size=3)
    return v / np.linalg.norm(v)


# ---------------------------------------------------------------------------------- the scene
class RandomizedScene:
    """A :class:`~glovla.sim.scene.SceneBuilder`: the clean task with a randomized look per episode.

    ``name``: the scene's id (default: ``randomized-`` and a hash of the config)."""

    def __init__(self, config: RandomizationConfig | None = None, name: str | None = None):
        self.config = config or RandomizationConfig()
        self._name = name

    @property
    def id(self) -> str:
        return self._name or f"randomized-{zlib.crc32(self.config.to_json().encode()):08x}"

    def build(self, task) -> _BuiltRandomizedScene:
        return _BuiltRandomizedScene(self, task)


class _BuiltRandomizedScene:
    def __init__(self, builder: RandomizedScene, task):
        self._builder = builder
        self._task = task
        self.config = builder.config
        self.last_look: dict | None = None  # what the last reset drew (for tests and previews)

    @property
    def id(self) -> str:
        return self._builder.id

    @property
    def bddl_name(self) -> str:
        return f"{self.id}_{self._task.short_name}.bddl"

    def bddl(self, source: str) -> str:
        return source  # the scene's layout and goal are the clean task's

    def bind(self, inner_env) -> None:
        import mujoco

        m = inner_env.sim.model._model
        self._model = m
        mats: dict[str, set[int]] = {"floor": set(), "walls": set()}
        for g in range(m.ngeom):
            name = (mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, g) or "").lower()
            part = "floor" if name == "floor" else "walls" if name.startswith("wall") else None
            if part and m.geom_matid[g] >= 0:
                mats[part].add(int(m.geom_matid[g]))
        self._mats = {p: sorted(ids) for p, ids in mats.items()}
        self._texs = {p: sorted({int(m.mat_texid[i][1]) for i in ids if m.mat_texid[i][1] >= 0})
                      for p, ids in self._mats.items()}
        self._orig = {
            "mat_rgba": m.mat_rgba.copy(),
            "tex": {t: m.tex_data[m.tex_adr[t]: m.tex_adr[t] + self._tex_size(t)].copy()
                    for ts in self._texs.values() for t in ts},
            "light_diffuse": m.light_diffuse.copy(), "light_ambient": m.light_ambient.copy(),
            "light_specular": m.light_specular.copy(), "light_dir": m.light_dir.copy(),
            "headlight": (m.vis.headlight.ambient.copy(), m.vis.headlight.diffuse.copy(),
                          m.vis.headlight.specular.copy()),
        }
        self._cam = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_CAMERA, "agentview")
        if self._cam >= 0:
            self._orig["cam_pos"] = m.cam_pos[self._cam].copy()
            self._orig["cam_quat"] = m.cam_quat[self._cam].copy()

    def _tex_size(self, t: int) -> int:
        m = self._model
        return int(m.tex_width[t] * m.tex_height[t] * m.tex_nchannel[t])

    def reset(self, sim, state) -> None:
        import mujoco

        sim.raw_env.set_init_state(state)
        c, m, o = self.config, self._model, self._orig
        rng = np.random.default_rng([int(c.seed), zlib.crc32(np.asarray(state, dtype=np.float64).tobytes())])
        look: dict = {"textures": {}}
        m.mat_rgba[:] = o["mat_rgba"]
        uploads = []
        for part, p in (("floor", c.p_floor), ("walls", c.p_walls)):
            new = bool(rng.random() < p)
            look["textures"][part] = new
            for t in self._texs[part]:
                adr, size = int(m.tex_adr[t]), self._tex_size(t)
                if new:
                    img = procedural_texture(int(m.tex_height[t]), int(m.tex_width[t]), rng)
                    if m.tex_nchannel[t] == 4:
                        img = np.concatenate([img, np.full(img.shape[:2] + (1,), 255, np.uint8)], axis=2)
                    m.tex_data[adr: adr + size] = img.reshape(-1)[:size]
                else:
                    m.tex_data[adr: adr + size] = o["tex"][t]
                uploads.append(t)
            for i in self._mats[part]:
                m.mat_rgba[i, :3] = o["mat_rgba"][i, :3] * rng.uniform(1 - c.tint, 1 + c.tint, 3)
        scale = float(math.exp(rng.uniform(math.log(c.light[0]), math.log(c.light[1]))))
        colour = rng.uniform(1 - c.light_tint, 1 + c.light_tint, 3)
        m.light_diffuse[:] = o["light_diffuse"] * scale * colour
        m.light_ambient[:] = o["light_ambient"] * scale * colour
        m.light_specular[:] = o["light_specular"] * scale
        for k, v in zip(("ambient", "diffuse", "specular"), o["headlight"]):
            getattr(m.vis.headlight, k)[:] = v * scale
        for i in range(m.nlight):
            d = _turn(o["light_dir"][i], _random_axis(rng), math.radians(rng.uniform(0, c.light_turn_deg)))
            m.light_dir[i] = d / np.linalg.norm(d)
        look["light_scale"] = scale
        if self._cam >= 0:
            m.cam_pos[self._cam] = o["cam_pos"] + rng.uniform(-c.camera_shift_m, c.camera_shift_m, 3)
            q = np.zeros(4)
            axis, angle = _random_axis(rng), math.radians(rng.uniform(0, c.camera_turn_deg))
            mujoco.mju_axisAngle2Quat(q, axis, angle)
            out = np.zeros(4)
            mujoco.mju_mulQuat(out, q, o["cam_quat"])
            m.cam_quat[self._cam] = out
        mujoco.mj_camlight(m, sim.raw_env.env.sim.data._data)  # camera and light poses follow the model
        sim.renderer.upload_textures(uploads)
        self.last_look = look


# ---------------------------------------------------------------------------------- validation looks
#: Seeds of the validation looks are ``VALIDATION_SEED + K`` for look ``K``; no training default
#: uses them (``glovla demos generate --randomize`` draws from seed 0).
VALIDATION_SEED = 10_000
LOOK_PREFIX = "look-"


def validation_look(k: int) -> RandomizedScene:
    """Validation look ``k`` (>= 1), scene id ``look-k``: the clean task with procedural floor and
    wall textures in place of its own (always) and material colours 1 +- 0.3; lights and the
    camera as in the standard scene. The same look for every task at one init state
    (the draw depends on (seed, init state)).

    A held-out appearance set for choosing a training recipe by measurement (``glovla eval
    --suite validation_looks``): rendered by the simulator with its lighting, not pasted into
    frames, and separate from LIBERO-Challenge, whose generator, levels and assets it never uses.
    """
    if isinstance(k, bool) or not isinstance(k, int) or k < 1:
        raise InvalidValueError(f"validation looks are numbered from 1, got {k!r}")
    cfg = RandomizationConfig(seed=VALIDATION_SEED + k, p_floor=1.0, p_walls=1.0, tint=0.3, light=(1.0, 1.0),
                              light_tint=0.0, light_turn_deg=0.0, camera_shift_m=0.0, camera_turn_deg=0.0)
    return RandomizedScene(cfg, name=f"{LOOK_PREFIX}{k}")


def look_index(scene_id: str) -> int:
    """``"look-3"`` -> 3; ``KeyError`` naming the form for anything else."""
    if isinstance(scene_id, str) and scene_id.startswith(LOOK_PREFIX):
        tail = scene_id[len(LOOK_PREFIX):]
        if tail.isdigit() and int(tail) >= 1:
            return int(tail)
    raise KeyError(f"validation looks are named look-K with K >= 1, not {scene_id!r}")
