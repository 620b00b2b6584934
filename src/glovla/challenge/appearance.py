"""A LIBERO-Challenge scene's look: light, camera and floor/wall materials, from the scene seed.

The look depends on the scene seed only (not on the task or the init state): it is the scene's
appearance. :func:`sample_look` draws it, :func:`remember_appearance` keeps the model's original
values once per build, :func:`apply_look` writes the look on every reset.
"""

from __future__ import annotations

import math

import numpy as np

from glovla.challenge.perturbations import SceneSpec
from glovla.geometry import Rotation, quat_mul_wxyz

#: Materials a visual shift recolours (and retextures): the floor and the walls.
_MATERIALS = ("floorplane", "walls_mat")
#: 2D textures of LIBERO's floor arena that the floor and walls may swap between.
_ARENA_TEXTURES = ("texplane", "tex-wall", "tex-living_room")


def sample_look(spec: SceneSpec) -> dict:
    """Light, camera and material changes of ``spec``, from its seed (the same for every task)."""
    rng = np.random.default_rng([spec.seed, 2])
    look: dict = {}
    p = spec.get("illumination")
    if p is not None:
        q = p.params
        mode = p.options.get("mode") or ("dark" if rng.random() < 0.5 else "bright")
        u = rng.uniform(-1, 1, 3)
        look["light"] = {
            "mode": mode,
            "scale": q["dark_scale"] if mode == "dark" else q["bright_scale"],
            "color": np.clip(1.0 + q["tint"] * u / max(np.abs(u).max(), 1e-9), 0.0, 2.0),
            "tilt_axis": np.r_[rng.normal(size=2), 0.0],
            "tilt_rad": math.radians(q["tilt_deg"]),
        }
    p = spec.get("visual_shift")
    if p is not None:
        q = p.params
        shift = rng.normal(size=3)
        look["camera"] = {
            "shift": q["cam_shift"] * shift / np.linalg.norm(shift),
            "rot_axis": rng.normal(size=3),
            "rot_rad": math.radians(q["cam_rot_deg"]),
            "fov_delta": q["fov_deg"] * (1 if rng.random() < 0.5 else -1),
        }
        look["materials"] = {
            "tint": {m: np.clip(1.0 + q["tint"] * rng.uniform(-1, 1, 3), 0.0, 1.5) for m in _MATERIALS},
            "retexture": bool(q["retexture"]),
            "pick": rng.random(len(_MATERIALS)),
        }
    return look


def remember_appearance(raw) -> dict:
    """The model's original light, camera and material values, which :func:`apply_look` starts from."""
    import mujoco

    cam = mujoco.mj_name2id(raw, mujoco.mjtObj.mjOBJ_CAMERA, "agentview")
    mats = {m: mujoco.mj_name2id(raw, mujoco.mjtObj.mjOBJ_MATERIAL, m) for m in _MATERIALS}
    tex2d = {mujoco.mj_id2name(raw, mujoco.mjtObj.mjOBJ_TEXTURE, t): t for t in range(raw.ntex)
             if raw.tex_type[t] == mujoco.mjtTexture.mjTEXTURE_2D}
    return {
        "light_diffuse": raw.light_diffuse.copy(),
        "light_ambient": raw.light_ambient.copy(),
        "light_specular": raw.light_specular.copy(),
        "light_dir": raw.light_dir.copy(),
        "headlight": (raw.vis.headlight.ambient.copy(), raw.vis.headlight.diffuse.copy(),
                      raw.vis.headlight.specular.copy()),
        "cam": cam,
        "cam_pos": raw.cam_pos[cam].copy(),
        "cam_quat": raw.cam_quat[cam].copy(),
        "cam_fovy": float(raw.cam_fovy[cam]),
        "mats": mats,
        "mat_rgba": {m: raw.mat_rgba[i].copy() for m, i in mats.items() if i >= 0},
        "mat_texid": {m: raw.mat_texid[i].copy() for m, i in mats.items() if i >= 0},
        "arena_textures": [tex2d[n] for n in _ARENA_TEXTURES if n in tex2d],
    }


def apply_look(raw, orig: dict, look: dict) -> None:
    """Set light, camera and material values of ``look`` on the raw model, from ``orig``.

    Starts from the originals (:func:`remember_appearance`), so applying twice is a no-op.
    """
    o = orig
    raw.light_diffuse[:] = o["light_diffuse"]
    raw.light_ambient[:] = o["light_ambient"]
    raw.light_specular[:] = o["light_specular"]
    raw.light_dir[:] = o["light_dir"]
    hl = raw.vis.headlight
    hl.ambient[:], hl.diffuse[:], hl.specular[:] = (a.copy() for a in o["headlight"])
    cam = o["cam"]
    raw.cam_pos[cam] = o["cam_pos"]
    raw.cam_quat[cam] = o["cam_quat"]
    raw.cam_fovy[cam] = o["cam_fovy"]
    for m, i in o["mats"].items():
        if i >= 0:
            raw.mat_rgba[i] = o["mat_rgba"][m]
            raw.mat_texid[i] = o["mat_texid"][m]
    light = look.get("light")
    if light is not None:
        s, col = light["scale"], light["color"]
        raw.light_diffuse[:] = o["light_diffuse"] * s * col
        raw.light_ambient[:] = o["light_ambient"] * s * col
        raw.light_specular[:] = o["light_specular"] * s
        hl.ambient[:] = o["headlight"][0] * s * col
        hl.diffuse[:] = o["headlight"][1] * s * col
        hl.specular[:] = o["headlight"][2] * s
        import mujoco

        q = Rotation.from_axis_angle(light["tilt_axis"], light["tilt_rad"]).wxyz()
        for i in range(raw.nlight):
            d = np.zeros(3)
            mujoco.mju_rotVecQuat(d, o["light_dir"][i], q)
            raw.light_dir[i] = d / np.linalg.norm(d)
    camera = look.get("camera")
    if camera is not None:
        raw.cam_pos[cam] = o["cam_pos"] + camera["shift"]
        turn = Rotation.from_axis_angle(camera["rot_axis"], camera["rot_rad"]).wxyz()
        raw.cam_quat[cam] = quat_mul_wxyz(turn, o["cam_quat"])  # the model's quaternion as stored
        raw.cam_fovy[cam] = o["cam_fovy"] + camera["fov_delta"]
    mats = look.get("materials")
    if mats is not None:
        texs = o["arena_textures"]
        for j, (m, i) in enumerate(o["mats"].items()):
            if i < 0:
                continue
            raw.mat_rgba[i, :3] = o["mat_rgba"][m][:3] * mats["tint"][m]
            cur = int(o["mat_texid"][m][1])
            choices = [t for t in texs if t != cur]
            if mats["retexture"] and choices:
                raw.mat_texid[i, 1] = choices[int(mats["pick"][j] * len(choices)) % len(choices)]
