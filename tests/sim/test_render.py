"""Rendering profiles: the frustum test on literal inputs, and on the simulator: the faithful
profile's pixels equal robosuite's own renderer's, the fast one's differ, and closing one
simulator leaves another's frames intact."""

import gc
import os
import weakref

import numpy as np
import pytest

from glovla.sim import SimConfig
from glovla.sim.render import PROFILES, frustum_planes, profile, spheres_outside

# A camera at the origin looking along +x with +z up; right is then -y. The near plane 1 m ahead
# spans [-1, 1] x [-1, 1] m, so the frustum is a 90-degree pyramid.
PLANES = frustum_planes([0, 0, 0], [1, 0, 0], [0, 0, 1], 1.0, -1.0, 1.0, -1.0, 1.0)


def test_frustum_planes_contain_the_view_axis_and_exclude_what_is_behind_or_beside():
    def inside(p):
        return bool(np.all(PLANES[:, :3] @ np.asarray(p, float) + PLANES[:, 3] >= 0))

    assert inside([2, 0, 0]) and inside([5, 4.9, -4.9])
    assert not inside([0.5, 0, 0])  # before the near plane
    assert not inside([-3, 0, 0])  # behind the camera
    assert not inside([2, -2.1, 0])  # right of the view (right is -y)
    assert not inside([2, 0, 2.1])  # above it
    np.testing.assert_allclose(np.linalg.norm(PLANES[:, :3], axis=1), 1.0)


def test_spheres_outside_on_literal_spheres():
    centers = [[3, 0, 0], [3, -4, 0], [3, -4, 0], [-1, 0, 0], [-1, 0, 0], [3, 0, 3.3]]
    radii = [0.1, 0.5, 1.0, 0.5, 2.5, 0.2]
    # right-side plane: x - 3 >= ... ; distance of (3, -4, 0) to it is (3 - 4) / sqrt(2) = -0.707
    assert spheres_outside(PLANES, centers, radii).tolist() == [False, True, False, True, False, True]


def test_a_sphere_called_outside_has_no_point_inside_the_frustum():
    rng = np.random.default_rng(0)
    centers = rng.uniform(-4, 6, (400, 3))
    radii = rng.uniform(0.05, 2.0, 400)
    out = spheres_outside(PLANES, centers, radii)
    assert 50 < out.sum() < 350  # both kinds occur
    dirs = rng.normal(size=(64, 3))
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    for c, r in zip(centers[out], radii[out]):
        pts = c + r * np.vstack([dirs * s for s in (0.0, 0.5, 1.0)])
        assert not np.any(np.all(pts @ PLANES[:, :3].T + PLANES[:, 3] >= 0, axis=1))


def test_profiles_and_bad_names():
    assert PROFILES["faithful"].cull and PROFILES["faithful"].msaa
    assert not PROFILES["reference"].cull
    assert not PROFILES["fast"].msaa
    with pytest.raises(ValueError, match="faithful"):
        profile("quick")
    with pytest.raises(ValueError, match="render profile"):
        SimConfig(render_profile="quick")


def _moves(n, seed=3):
    rng = np.random.default_rng(seed)
    return [np.r_[0.8 * rng.uniform(-1, 1, 6), [1.0 if i > n // 2 else -1.0]] for i in range(n)]


@pytest.mark.sim
@pytest.mark.parametrize("scene", [None, "hard-03"])
def test_faithful_frames_equal_robosuites_own_render(sim, scene):
    from glovla.sim.render import FrameRenderer

    sim.reset("butter", 2, scene=scene)
    mjsim = sim.raw_env.env.sim
    ref, faithful = FrameRenderer(mjsim, "reference"), FrameRenderer(mjsim, "faithful")
    cams = (sim.config.agentview_camera, sim.config.wrist_camera)
    for i, a in enumerate(_moves(24)):
        sim.step(a)
        if i % 3 == 0:
            for cam in cams:
                np.testing.assert_array_equal(faithful.render(cam, 64), ref.render(cam, 64), err_msg=f"{cam} {i}")
    assert faithful.frames == ref.frames == 16
    assert faithful.culled_geoms > 16  # culling really dropped geoms (the wrist sees little of the arm)


@pytest.mark.sim
def test_fast_profile_changes_edges_only(sim):
    from glovla.scenes import simulator
    from glovla.sim.render import FrameRenderer

    sim.reset("milk", 0)
    before = FrameRenderer(sim.raw_env.env.sim, "reference").render(sim.config.agentview_camera, 64)
    with simulator(SimConfig(image_size=64, render_profile="fast")) as fast:
        fast.reset("milk", 0)
        img = fast.observe(pixels=True)["image"]
        assert fast.raw_env.env.sim.model.vis.quality.offsamples == 0
    changed = np.abs(img.astype(int) - before[::-1, ::-1]).max(axis=-1)
    # Without anti-aliasing the edges differ (15 % of the pixels at all, 4 % by more than 32
    # levels, milk init 0, 64 px), and the rest of the image does not.
    assert 0.02 < (changed > 0).mean() < 0.3
    assert (changed > 32).mean() < 0.1


@pytest.mark.sim
def test_rebuilding_one_simulator_leaves_every_frame_intact(sim):
    """MuJoCo frees GL objects in whichever GL context is current; an environment's must go at
    once, in its own context, not later in another simulator's (or its successor's), even when
    somebody still holds its renderer."""
    from glovla.scenes import simulator

    with simulator(SimConfig(image_size=64)) as other:
        other.reset("milk", 0)
        sim.reset("milk", 0)
        milk = sim.observe(pixels=True)["image"]  # the shared simulator's context is current
        old = weakref.ref(other.renderer.ctx)
        other.reset("ketchup", 0)  # a new environment; the old one is closed
        assert old() is None
        ketchup = other.observe(pixels=True)["image"]
        np.testing.assert_array_equal(sim.observe(pixels=True)["image"], milk)
        sim.reset("ketchup", 0)
        np.testing.assert_array_equal(sim.observe(pixels=True)["image"], ketchup)
        # a renderer held across a rebuild: freed at the rebuild, so collecting it later frees
        # nothing of the new context's (it used to darken the new scene's frames)
        held = other.renderer
        other.reset("milk", 0)
        with pytest.raises(RuntimeError, match="closed or rebuilt"):
            held.render(other.config.agentview_camera, 64)
        seg = other.renderer.render_segmentation(other.config.agentview_camera, 64)
        del held
        gc.collect()
        np.testing.assert_array_equal(other.observe(pixels=True)["image"], milk)
        np.testing.assert_array_equal(other.renderer.render_segmentation(other.config.agentview_camera, 64), seg)


@pytest.mark.sim
def test_a_rebuilt_simulator_frees_the_first_environment_in_a_fresh_process():
    """PyOpenGL keeps the import error of its missing accelerator, whose traceback held every
    frame on the stack at the first import: the first environment built in a process was never
    freed. Needs a fresh process: the import happens once."""
    import subprocess
    import sys

    code = (
        "import gc, weakref\n"
        "from glovla.sim import LiberoSim, SimConfig\n"
        "def first(sim):\n"
        "    sim.reset('milk', 0)\n"
        "    return weakref.ref(sim.raw_env.env.sim)\n"
        "sim = LiberoSim(SimConfig(image_size=32))\n"
        "ref = first(sim)\n"
        "sim.reset('ketchup', 0)\n"
        "gc.collect()\n"
        "print('FIRST_ALIVE', ref() is not None)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=600)
    assert "FIRST_ALIVE False" in out.stdout, out.stdout[-2000:] + out.stderr[-2000:]


@pytest.mark.sim
def test_the_upstream_profile_gives_back_mujoco_332s_frames():
    """LIBERO's reference stack pins MuJoCo 3.3.2; the pinned 3.17 decodes textures as sRGB and
    renders darker. The stored frame was rendered by MuJoCo 3.3.2 (robosuite's renderer, the
    official init state, no physics step; ``benchmarks/render_parity.py``)."""
    from pathlib import Path

    from PIL import Image

    from glovla.scenes import simulator
    from glovla.sim.tasks import get_task

    ref = np.asarray(Image.open(Path(__file__).parents[1] / "data" / "mujoco332_alphabet_soup_init0_128.png"),
                     dtype=np.float64)
    frames = {}
    for name in ("upstream", "faithful"):
        with simulator(SimConfig(image_size=128, render_profile=name)) as sim:
            sim.reset(get_task("alphabet_soup"), 0, warmup=False)
            frames[name] = np.concatenate([sim.render(c, 128) for c in ("agentview", "robot0_eye_in_hand")], 1)
    up = frames["upstream"].astype(np.float64)
    assert np.abs(up - ref).mean() < 0.5 and np.abs(up - ref).max() <= 16
    assert frames["faithful"].mean() < 0.8 * ref.mean()  # why the profile exists
    assert PROFILES["upstream"].linear_textures and not PROFILES["faithful"].linear_textures


# ------------------------------------------------------------------ coarse meshes (the lod profile)
def _grid_mesh(n=21, step=0.001):
    """A flat n x n vertex grid of ``step`` m spacing, two triangles per square, wound +z."""
    ys, xs = np.mgrid[0:n, 0:n]
    vert = np.stack([xs.ravel() * step, ys.ravel() * step, np.zeros(n * n)], 1)
    i = (ys[:-1, :-1] * n + xs[:-1, :-1]).ravel()
    face = np.concatenate([np.stack([i, i + 1, i + n + 1], 1), np.stack([i, i + n + 1, i + n], 1)])
    return vert, face


def test_vertex_clustering_keeps_original_vertices_and_drops_collapsed_and_repeated_faces():
    from glovla.sim.meshes import cluster_faces

    vert, face = _grid_mesh()
    kept, tri = cluster_faces(vert, face, 0.0001)  # a cell smaller than the spacing: every face stays
    np.testing.assert_array_equal(kept, np.arange(len(face)))
    np.testing.assert_array_equal(tri, face)
    kept, tri = cluster_faces(vert, face, 0.005)
    assert 0 < len(tri) < 0.1 * len(face)  # 800 faces -> a few dozen
    assert np.all(np.diff(kept) > 0) and kept.max() < len(face)
    assert np.all((tri[:, 0] != tri[:, 1]) & (tri[:, 1] != tri[:, 2]) & (tri[:, 0] != tri[:, 2]))
    assert len(np.unique(np.sort(tri, axis=1), axis=0)) <= len(tri)  # (a repeat would be the same winding)
    rolled = np.array([np.roll(t, -np.argmin(t)) for t in tri])
    assert len(np.unique(rolled, axis=0)) == len(tri)  # no face twice with one winding
    # each corner moved to a vertex of its own cell, at most a cell's diagonal away
    moved = np.linalg.norm(vert[tri] - vert[face[kept]], axis=2)
    assert moved.max() <= 0.005 * np.sqrt(3) + 1e-12
    with pytest.raises(ValueError, match="cell"):
        cluster_faces(vert, face, 0.0)


def test_the_clustering_cache_returns_the_same_faces_per_mesh_and_cell_and_stays_bounded(monkeypatch):
    from glovla.sim import meshes

    monkeypatch.setattr(meshes, "_COARSE", meshes.OrderedDict())
    monkeypatch.setattr(meshes, "COARSE_CACHE_SIZE", 2)
    calls = []
    real = meshes.cluster_faces
    monkeypatch.setattr(meshes, "cluster_faces", lambda *a: calls.append(a[2]) or real(*a))
    vert, face = _grid_mesh()
    first = meshes.coarse_faces(vert, face, 0.005)
    first[1][:] = -1  # a copy: writing to it leaves the cache alone
    again = meshes.coarse_faces(vert.copy(), face.copy(), 0.005)  # equal arrays, other objects
    assert calls == [0.005]
    for got, want in zip(again, real(vert, face, 0.005)):
        np.testing.assert_array_equal(got, want)
    meshes.coarse_faces(vert, face, 0.004)
    meshes.coarse_faces(vert + 1.0, face, 0.005)  # other vertices: another entry
    assert calls == [0.005, 0.004, 0.005] and len(meshes._COARSE) == 2  # the oldest dropped


@pytest.mark.sim
def test_the_lod_profile_draws_coarse_meshes_and_leaves_the_physics_model_alone(sim):
    from glovla.scenes import simulator

    sim.reset("milk", 0)
    before = sim.observe(pixels=True)
    ref = sim.raw_env.env.sim.model._model
    with simulator(SimConfig(image_size=64, render_profile="lod")) as lod:
        obs = lod.reset("milk", 0)
        img = lod.observe(pixels=True)
        stats = lod.renderer.lod
        cam = lod.config.agentview_camera
        small = lod.renderer.render(cam, 64)
        lod.renderer.render(cam, 96)  # outgrows the buffer: a new context, coarse meshes again
        assert lod.renderer.contexts_remade == 1 and lod.renderer.ctx.con.offWidth == 96
        np.testing.assert_array_equal(lod.renderer.render(cam, 64), small)
        m = lod.raw_env.env.sim.model._model  # after the upload: the meshes the faithful model has
        for name in ("mesh_face", "mesh_facenum", "mesh_facenormal", "mesh_facetexcoord", "mesh_vert"):
            np.testing.assert_array_equal(getattr(m, name), getattr(ref, name), err_msg=name)
        for a in _moves(10):
            lod.step(a)
            sim.step(a)
        np.testing.assert_array_equal(lod.get_state(), sim.get_state())  # the same physics
    np.testing.assert_array_equal(obs["state"], before["state"])
    assert stats["meshes"] >= 10 and stats["faces_after"] < 0.5 * stats["faces_before"]
    for key in ("image", "wrist_image"):
        d = np.abs(img[key].astype(int) - before[key].astype(int)).max(axis=-1)
        # silhouettes move by up to a cell (4 mm): ~5 % of the pixels by more than 8 levels at 64 px
        assert 0.0 < (d > 8).mean() < 0.12 and d.mean() < 4.0, key


@pytest.mark.sim
def test_released_texture_pixels_leave_frames_alone_and_come_back_from_the_gl_context(sim, tmp_path):
    """The model's 2D texture pixels are given back once uploaded (the default); frames equal a
    build that keeps them, a frame larger than the offscreen buffer (robosuite makes a new
    context, which uploads tex_data) too, and restoring reads the exact bytes back. The build
    also frees MuJoCo's spec of the compiled XML and fits the render buffers to the camera size
    and a 1 px shadow map (glovla.sim.memory): frames equal robosuite's buffers', also after a
    light starts casting shadows (the context is made again with the full map)."""
    import mujoco

    from glovla.scenes import simulator
    from glovla.sim.textures import TEXTURE_2D

    with simulator(SimConfig(image_size=64, release_texture_pixels=False, fit_render_buffers=False)) as keep:
        for s in (keep, sim):
            s.reset("butter", 1, scene="hard-03")
        with pytest.raises(mujoco.FatalError, match="No XML model loaded"):  # SimConfig.keep_last_xml
            mujoco.mj_saveLastXML(os.path.join(str(tmp_path), "last.xml"), sim.raw_env.env.sim.model._model)
        m, kept = sim.raw_env.env.sim.model._model, keep.raw_env.env.sim.model._model
        r = sim.renderer
        assert r.released and r.released_bytes > 100 * 2**20  # hard-03: 137 MiB
        assert keep.renderer.released == ()
        assert all(m.tex_type[t] == TEXTURE_2D for t in r.released)
        t = max(r.released, key=lambda i: m.tex_width[i] * m.tex_height[i])
        adr, size = int(m.tex_adr[t]), int(m.tex_width[t] * m.tex_height[t] * m.tex_nchannel[t])
        mid = slice(adr + size // 4, adr + size // 2)
        assert not m.tex_data[mid].any() and kept.tex_data[mid].any()  # really given back
        for a in _moves(6):
            for s in (sim, keep):
                s.step(a)
        for cam in (sim.config.agentview_camera, sim.config.wrist_camera):
            np.testing.assert_array_equal(sim.render(cam), keep.render(cam), err_msg=cam)
        big = r.ctx.con.offWidth + 16  # a new MjrContext: the pixels are read back first
        np.testing.assert_array_equal(sim.render(sim.config.agentview_camera, big),
                                      keep.render(keep.config.agentview_camera, big))
        assert r.ctx.con.offWidth == big and r.released and r.contexts_remade == 1  # released again
        np.testing.assert_array_equal(sim.observe(pixels=True)["image"], keep.observe(pixels=True)["image"])
        r.restore_texture_pixels()
        assert r.released == ()
        np.testing.assert_array_equal(m.tex_data, kept.tex_data)  # byte for byte as built
        # fitted buffers: a 1 px shadow map while no light casts shadows (the framebuffer grew above)
        assert keep.renderer.ctx.con.shadowSize == 4096 and r.ctx.con.shadowSize == 1
        assert not m.light_castshadow.any() and r.shadow_size == 4096 and r.contexts_remade == 1
        unlit = sim.observe(pixels=True)["image"]
        for s in (sim, keep):
            s.raw_env.env.sim.model._model.light_castshadow[:] = True
        shadowed = sim.observe(pixels=True)
        assert r.contexts_remade == 2 and r.ctx.con.shadowSize == 4096
        assert (shadowed["image"] != unlit).any()  # the shadows are drawn
        for key in ("image", "wrist_image"):
            np.testing.assert_array_equal(shadowed[key], keep.observe(pixels=True)[key], err_msg=key)
        for s in (sim, keep):
            s.raw_env.env.sim.model._model.light_castshadow[:] = False  # as the next test expects


@pytest.mark.sim
@pytest.mark.parametrize("scene", [None, "clutter-3"])
def test_culled_segmentation_equals_robosuites_labels(sim, scene):
    """Segmentation renders (background masks, the depth localizer) cull like RGB frames and give
    robosuite's (objtype, objid) labels pixel for pixel."""
    sim.reset("ketchup", 3, scene=scene)
    r, msim = sim.renderer, sim.raw_env.env.sim
    culled = r.culled_geoms
    for a in _moves(8, seed=5):
        sim.step(a)
        for cam in (sim.config.agentview_camera, sim.config.wrist_camera):
            got = r.render_segmentation(cam, 64)
            np.testing.assert_array_equal(got, msim.render(64, 64, camera_name=cam, segmentation=True), err_msg=cam)
            assert got.shape == (64, 64, 2) and (got[..., 0] >= 0).mean() > 0.5  # labelled, not blank
    assert r.culled_geoms == culled  # segmentation does not count as RGB frames
    assert r.segment_culled_geoms > 16  # but it culls (the wrist sees little of the arm)
