"""Camera frames with less work: rendering profiles and view-frustum culling.

On this project's machines MuJoCo draws through Mesa's software rasterizer (llvmpipe), and a
frame's cost is set by the mesh triangles it has to process (about 300 k in a LIBERO-Object
scene: the basket alone has 66 k), not by the number of pixels: an empty scene renders in under
1 ms, the full one in ~55 ms at 64 px or 128 px. Two ways to draw less:

- **culling** (pixel-identical): before drawing, every mesh geom whose bounding sphere lies wholly
  outside the camera's view frustum is dropped from the frame's scene. Such a geom can produce no
  fragment, so the image is the same bit for bit. It only holds when nothing is drawn from another
  viewpoint, so culling switches itself off for a frame in which a light casts shadows (shadow
  maps see from the light) or a plane or box reflects (MuJoCo draws the scene mirrored). The wrist
  camera sees little of the arm behind it, so most of what culling drops is dropped there
  (``benchmarks/render_cost.py`` prints how much: 41 % of the geoms over both cameras).
- **no multisampling** (changes pixels): MuJoCo's offscreen buffer uses 4x MSAA by default; a
  buffer without it costs about a third less per frame but anti-aliases no edge.

- **texture colour space** (changes pixels): MuJoCo 3.3.3 added a colour space to textures
  (``mjModel.tex_colorspace``) and decodes LIBERO's PNG textures as sRGB; up to 3.3.2 every
  texture was taken as linear. The same scene therefore renders much darker under the MuJoCo we
  pin than under LIBERO's reference stack (which pins 3.3.2, the look of LIBERO's datasets and of
  the public checkpoints trained on them): agentview frames 26 % darker, the floor 31 %
  (``benchmarks/render_parity.py``). Marking every texture linear gives back 3.3.2's frames.

Profiles (``SimConfig(render_profile=...)``):

============  =======  ======  ========  ========================================================
profile       culling  MSAA    textures  pixels
============  =======  ======  ========  ========================================================
reference     no       model   model     robosuite's ``MjSim.render``, unchanged
faithful      yes      model   capped    ``reference``'s to within 2 levels (the texture cap:
                                         culling alone is bit-identical; simulator tests check both)
fast          yes      off     capped    differ at edges; measured by ``benchmarks/render_cost.py``
upstream      yes      model   linear,   MuJoCo 3.3.2's frames, i.e. LIBERO's reference stack's
                               capped    (checked against a 3.3.2 frame by the simulator tests)
lod           yes      model   capped    meshes drawn coarse (:mod:`glovla.sim.meshes`: vertex
                                         clustering on a 4 mm grid): silhouettes move by up to a
                                         cell (11.6 % of the pixels at 64 px, 2.6x cheaper than
                                         ``faithful``; ``benchmarks/render_cost.py``)
============  =======  ======  ========  ========================================================

"capped": the model is built with 2D textures of at most :data:`TEXTURE_CAP_PX` px (only the
basket's 4096 px scan is larger), which saves ~135 MB per worker (:mod:`glovla.sim.textures`).

``faithful`` is the default, and the look our demos and policies were made with. ``upstream``
is for policies trained on LIBERO's own data (``glovla eval`` picks it for remote policies).
``fast`` and ``lod`` are for exploration: a number produced with one is not comparable with one
produced with the others until both policies are re-evaluated under it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class RenderProfile:
    """How frames are drawn.

    Attributes:
        cull: drop mesh geoms outside the view frustum before drawing (pixel-identical).
        msaa: keep the model's multisample count (``vis.quality.offsamples``); ``False`` = none.
        linear_textures: take every texture as linear colour, as MuJoCo <= 3.3.2 did (no effect
            on a MuJoCo without texture colour spaces).
        max_texture_px: build the model with 2D textures shrunk to this size, px
            (:mod:`glovla.sim.textures`); ``None`` = as LIBERO ships them.
        mesh_cell_m: draw meshes of more than :data:`LOD_MIN_FACES` faces vertex-clustered on a
            grid of this cell, m (:mod:`glovla.sim.meshes`; the physics keeps the originals);
            ``None`` = as the model has them.
    """

    cull: bool
    msaa: bool
    linear_textures: bool = False
    max_texture_px: int | None = None
    mesh_cell_m: float | None = None


#: px: the texture cap of the profiles that use one (frames within 2 levels, glovla.sim.textures)
TEXTURE_CAP_PX = 2048
#: the ``lod`` profile's vertex-clustering cell, m, and the smallest mesh it coarsens, faces
LOD_CELL_M = 0.004
LOD_MIN_FACES = 2000

PROFILES: dict[str, RenderProfile] = {
    "reference": RenderProfile(cull=False, msaa=True),
    "faithful": RenderProfile(cull=True, msaa=True, max_texture_px=TEXTURE_CAP_PX),
    "fast": RenderProfile(cull=True, msaa=False, max_texture_px=TEXTURE_CAP_PX),
    "upstream": RenderProfile(cull=True, msaa=True, linear_textures=True, max_texture_px=TEXTURE_CAP_PX),
    "lod": RenderProfile(cull=True, msaa=True, max_texture_px=TEXTURE_CAP_PX, mesh_cell_m=LOD_CELL_M),
}
DEFAULT_PROFILE = "faithful"
#: the profile for policies trained on images of LIBERO's reference stack (MuJoCo 3.3.2)
UPSTREAM_PROFILE = "upstream"
#: Profiles whose frames agree share a class (``reference`` and ``faithful``: the same geoms drawn,
#: bit for bit on one model; the texture cap keeps them within 2 levels); records made under one
#: class are never mixed with another's.
PIXEL_CLASS = {"reference": "exact", "faithful": "exact", "fast": "fast", "upstream": "upstream", "lod": "lod"}

#: Bounding spheres are inflated by this factor plus :data:`CULL_SLACK_M` before the test, so
#: float round-off in the frustum planes can never drop a geom that reaches into the view.
CULL_RADIUS_MARGIN = 1.05
CULL_SLACK_M = 1e-3


def profile(name: str) -> RenderProfile:
    """The :class:`RenderProfile` called ``name``; ``ValueError`` names the choices."""
    try:
        return PROFILES[name]
    except KeyError:
        raise ValueError(f"render profile must be one of {sorted(PROFILES)}, got {name!r}") from None


def frustum_planes(pos, forward, up, near: float, left: float, right: float,
                   bottom: float, top: float) -> np.ndarray:
    """Inward unit normals of a perspective view frustum's near and four side planes.

    The camera sits at ``pos`` looking along ``forward`` with ``up`` as image up; the near plane
    is ``near`` m ahead and spans ``[left, right] x [bottom, top]`` m on it (OpenGL's
    ``glFrustum``). Returns (5, 4) rows ``(n, d)``: a point ``x`` is inside when
    ``n . x + d >= 0`` for every row (the far plane is left out: it only trims, never adds).
    """
    pos, f, u = (np.asarray(v, dtype=np.float64) for v in (pos, forward, up))
    f = f / np.linalg.norm(f)
    u = u - f * (u @ f)
    u = u / np.linalg.norm(u)
    r = np.cross(f, u)
    normals = [
        f,                       # near: depth >= near
        near * r - left * f,     # x >= left at depth near (scaled with depth)
        -near * r + right * f,   # x <= right
        near * u - bottom * f,   # y >= bottom
        -near * u + top * f,     # y <= top
    ]
    rows = []
    for i, n in enumerate(normals):
        n = n / np.linalg.norm(n)
        d = -(n @ pos) - (near if i == 0 else 0.0)
        rows.append([*n, d])
    return np.asarray(rows)


def spheres_outside(planes: np.ndarray, centers: np.ndarray, radii: np.ndarray) -> np.ndarray:
    """Which spheres lie wholly outside the frustum ``planes`` (see :func:`frustum_planes`).

    Args:
        planes: (P, 4) inward ``(normal, offset)`` rows.
        centers: (N, 3) sphere centres, m.
        radii: (N,) radii, m (already inflated by any margin the caller wants).
    Returns (N,) bool: ``True`` where some plane has the whole sphere on its outer side.
    """
    centers = np.asarray(centers, dtype=np.float64).reshape(-1, 3)
    dist = centers @ planes[:, :3].T + planes[:, 3]  # (N, P) signed distances
    return np.any(dist < -np.asarray(radii, dtype=np.float64)[:, None], axis=1)


class FrameRenderer:
    """Renders RGB frames from a robosuite ``MjSim``'s offscreen context under one profile.

    Draws exactly what ``MjSim.render(width, height, camera_name=...)`` draws (same scene
    update, same context, same read-back), minus the geoms culling drops.

    Args:
        mjsim: the robosuite ``MjSim`` whose ``_render_context_offscreen`` exists.
        render_profile: a :class:`RenderProfile` or its name in :data:`PROFILES`.
        shadow_size: the shadow map, px, that the context was made without (its model's
            ``vis.quality.shadowsize`` was set small because no light cast shadows,
            :func:`glovla.sim.memory.fit_render_buffers`); the first draw after a light starts
            casting shadows makes a context with it. ``None``: the context's map is the model's.
    """

    def __init__(self, mjsim, render_profile: RenderProfile | str = DEFAULT_PROFILE,
                 shadow_size: int | None = None):
        import mujoco

        self._mj = mujoco
        self.profile = profile(render_profile) if isinstance(render_profile, str) else render_profile
        self.sim = mjsim
        self.model = mjsim.model._model
        self.data = mjsim.data._data
        self.frames = 0  # frames rendered
        self.drawn_geoms = 0  # geoms handed to mjr_render, summed over frames
        self.culled_geoms = 0  # geoms culling dropped, summed over frames
        self.segment_culled_geoms = 0  # the same over segmentation renders
        self.ctx = None
        self.lod = None  # what the profile's coarse meshes replaced (glovla.sim.meshes), if any
        self.released: tuple[int, ...] = ()  # 2D textures whose model pixels are given back
        self.closed = False  # set by close(): the simulator was closed or rebuilt
        self.shadow_size = shadow_size  # the shadow map (px) to draw with once a light casts shadows
        self.contexts_remade = 0  # render contexts made again (a larger frame, a shadow map)
        self.released_bytes = 0  # bytes of tex_data handed back to the OS by the last release
        self._attach()
        if self.profile.linear_textures:
            self._linear_textures()
        # One bounding sphere per mesh geom (the model's radius, inflated once here); -1 = never cull.
        m = self.model
        self._radius = np.where(m.geom_type == mujoco.mjtGeom.mjGEOM_MESH,
                                m.geom_rbound * CULL_RADIUS_MARGIN + CULL_SLACK_M, -1.0)

    def _attach(self) -> None:
        """Use the MjSim's current offscreen context, without multisampling if the profile says so."""
        ctx = self.sim._render_context_offscreen
        if ctx is None:
            raise RuntimeError("this MjSim has no offscreen render context")
        if self.released and ctx is not self.ctx:
            raise RuntimeError(
                "robosuite made a new render context after this model's texture pixels were released "
                "(FrameRenderer.release_texture_pixels); it would upload zeros. Build a new simulator, "
                "or build with SimConfig(release_texture_pixels=False).")
        if not self.profile.msaa and self.model.vis.quality.offsamples != 0:
            self.model.vis.quality.offsamples = 0
            ctx.con.free()
            ctx._set_mujoco_context_and_buffers()
        self.ctx = ctx
        self._wrap_growth(ctx)
        if self.profile.mesh_cell_m is not None:  # a new context holds the model's own meshes
            self._upload_coarse_meshes()

    def _upload_coarse_meshes(self) -> None:
        from glovla.sim.meshes import upload_coarse_meshes

        self.ctx.gl_ctx.make_current()
        self.lod = upload_coarse_meshes(self.model, self.ctx.con, self.profile.mesh_cell_m, LOD_MIN_FACES)

    def _wrap_growth(self, ctx) -> None:
        """Route robosuite's ``update_offscreen_size`` (a new ``MjrContext`` for a frame larger than
        the offscreen buffer) through :meth:`_remake_context`, once per context."""
        import weakref

        if "update_offscreen_size" in vars(ctx):
            return
        grow = type(ctx).update_offscreen_size
        owner, context = weakref.ref(self), weakref.ref(ctx)  # no reference cycles

        def update_offscreen_size(width, height):
            me, c = owner(), context()
            if me is None or me.ctx is not c or (width == c.con.offWidth and height == c.con.offHeight):
                return grow(c, width, height)
            me._remake_context(lambda: grow(c, width, height))

        ctx.update_offscreen_size = update_offscreen_size

    def _linear_textures(self) -> None:
        """Mark every texture linear and upload them again (a context made later uploads them so)."""
        cs = getattr(self.model, "tex_colorspace", None)
        if cs is None or self.model.ntex == 0:  # MuJoCo <= 3.3.2: textures are linear already
            return
        cs[:] = int(self._mj.mjtColorSpace.mjCOLORSPACE_LINEAR)
        self.upload_textures(range(self.model.ntex))

    def _mirrors_or_shadows(self, scn) -> bool:
        """Whether this frame draws from another viewpoint (shadow maps or reflections)."""
        mj = self._mj
        if scn.flags[mj.mjtRndFlag.mjRND_SHADOW] and any(
                scn.lights[i].castshadow for i in range(scn.nlight)):
            return True
        if scn.flags[mj.mjtRndFlag.mjRND_REFLECTION]:
            for i in range(scn.ngeom):
                g = scn.geoms[i]
                if g.reflectance > 0 and g.type in (mj.mjtGeom.mjGEOM_PLANE, mj.mjtGeom.mjGEOM_BOX):
                    return True
        return False

    def _cull(self, scn, width: int, height: int) -> int:
        """Turn the mesh geoms outside the frustum of ``scn``'s camera into no-draw geoms; how many."""
        mj = self._mj
        # mjr_render draws (without stereo) from the mean of the scene's two eye cameras, which
        # sit half an inter-pupillary distance to either side of the model camera.
        cam = mj.mjv_averageCamera(scn.camera[0], scn.camera[1])
        if cam.orthographic or self._mirrors_or_shadows(scn):
            return 0
        # mjr_render's projection: the vertical extent from the camera, the horizontal one from
        # the viewport's aspect ratio around frustum_center.
        half_w = 0.5 * (width / height) * (cam.frustum_top - cam.frustum_bottom)
        planes = frustum_planes(cam.pos, cam.forward, cam.up, cam.frustum_near,
                                cam.frustum_center - half_w, cam.frustum_center + half_w,
                                cam.frustum_bottom, cam.frustum_top)
        geom_obj = int(mj.mjtObj.mjOBJ_GEOM)
        idx = [i for i in range(scn.ngeom)
               if scn.geoms[i].objtype == geom_obj and self._radius[scn.geoms[i].objid] > 0]
        if not idx:
            return 0
        ids = np.fromiter((scn.geoms[i].objid for i in idx), dtype=np.int64, count=len(idx))
        out = spheres_outside(planes, self.data.geom_xpos[ids], self._radius[ids])
        for i, o in zip(idx, out):
            if o:
                scn.geoms[i].type = mj.mjtGeom.mjGEOM_NONE  # mjr_render draws nothing for it
        return int(out.sum())

    def upload_textures(self, texture_ids) -> None:
        """Send textures whose pixels were changed in the model (``tex_data``) to the GL context."""
        if self.sim._render_context_offscreen is not self.ctx:
            self._attach()
        self.ctx.gl_ctx.make_current()
        for t in texture_ids:
            self._mj.mjr_uploadTexture(self.model, self.ctx.con, int(t))

    def release_texture_pixels(self) -> int:
        """Hand the model's copy of its 2D textures' pixels back to the OS; returns the bytes.

        ``mjr_makeContext`` has uploaded every texture into the GL context, and drawing reads only
        that copy: ``model.tex_data`` is read again only when a new ``MjrContext`` uploads it,
        which robosuite's ``update_offscreen_size`` makes when a frame outgrows the offscreen
        buffer (and :meth:`make_current` for a shadow map). Every such re-creation goes through
        :meth:`_remake_context`: the pixels are read back from the current context first (level
        0, byte for byte as uploaded) and released again after. On this suite's
        scenes the release is 89 MiB (a clean scene) to 124-156 MiB (hard ones) of a worker's memory
        (``benchmarks/worker_memory.py``, ``docs/results/rendering/memory/``).

        Until :meth:`restore_texture_pixels`, a released texture's bytes in ``tex_data`` read as
        zeros (but for the partial pages at its ends): code that changes a texture writes it
        whole before uploading it (:meth:`upload_textures`), as :mod:`glovla.randomization` and
        the LIBERO-Plus scenes do. Cube and skybox textures are kept.
        """
        from glovla.sim.textures import TEXTURE_2D, release_pages

        m, con = self.model, self.ctx.con
        ids = tuple(t for t in range(min(m.ntex, con.ntexture))
                    if m.tex_type[t] == TEXTURE_2D and m.tex_nchannel[t] in (3, 4))
        total = 0
        for t in ids:
            adr, size = int(m.tex_adr[t]), int(m.tex_width[t] * m.tex_height[t] * m.tex_nchannel[t])
            total += release_pages(m.tex_data[adr:adr + size])
        self.released, self.released_bytes = ids, total
        return total

    def restore_texture_pixels(self) -> None:
        """Read the released textures back from the GL context into ``model.tex_data``."""
        if not self.released:
            return
        from OpenGL import GL

        m, con = self.model, self.ctx.con
        self.ctx.gl_ctx.make_current()
        pack = GL.glGetIntegerv(GL.GL_PACK_ALIGNMENT)
        GL.glPixelStorei(GL.GL_PACK_ALIGNMENT, 1)
        try:
            for t in self.released:
                w, h, c = int(m.tex_width[t]), int(m.tex_height[t]), int(m.tex_nchannel[t])
                GL.glBindTexture(GL.GL_TEXTURE_2D, int(con.texture[t]))
                pixels = GL.glGetTexImage(GL.GL_TEXTURE_2D, 0, GL.GL_RGB if c == 3 else GL.GL_RGBA,
                                          GL.GL_UNSIGNED_BYTE)
                adr = int(m.tex_adr[t])
                m.tex_data[adr:adr + w * h * c] = np.frombuffer(pixels, dtype=np.uint8)
        finally:
            GL.glBindTexture(GL.GL_TEXTURE_2D, 0)
            GL.glPixelStorei(GL.GL_PACK_ALIGNMENT, int(pack))
        self.released, self.released_bytes = (), 0

    def close(self) -> None:
        """Free the render context's GL objects now, in its own GL context (idempotent).

        MuJoCo deletes a context's textures, meshes and framebuffers in whichever GL context is
        current, and robosuite's render context frees them when it is garbage-collected, so a
        renderer somebody still held (``r = sim.renderer`` across a rebuild) would, collected
        later, delete objects of the same names in another simulator's context: its frames go
        dark. Freed here, that later free finds nothing left. Drawing afterwards raises.
        """
        if self.closed:
            return
        self.closed = True
        ctx = self.ctx
        if ctx is not None and getattr(ctx, "con", None) is not None:
            ctx.gl_ctx.make_current()
            ctx.con.free()

    def make_current(self) -> None:
        """Use robosuite's current offscreen context, made current: each robosuite context owns a
        GL context, and with several simulators in one process the one drawn into must be current
        (robosuite's own render assumes it is). Call it before drawing through robosuite directly.
        A context made with a small shadow map is made again with the full one once a light of
        the model casts shadows."""
        if self.closed:
            raise RuntimeError("this renderer's simulator was closed or rebuilt (a reset into another "
                               "task or scene); take sim.renderer again after the reset")
        if self.sim._render_context_offscreen is not self.ctx:  # robosuite made a new context
            self._attach()
        self.ctx.gl_ctx.make_current()
        if (self.shadow_size is not None and self.ctx.con.shadowSize < self.shadow_size
                and self.model.light_castshadow.any()):
            self.model.vis.quality.shadowsize = self.shadow_size
            self._remake_context()

    def _remake_context(self, make=None) -> None:
        """Make the context again (``make()``, default: from the model's settings as they are), with
        the textures' pixels and the profile's coarse meshes as the old one had them."""
        released = bool(self.released)
        self.restore_texture_pixels()  # a new MjrContext uploads tex_data
        ctx = self.ctx
        ctx.gl_ctx.make_current()
        if make is None:
            ctx.con.free()
            ctx._set_mujoco_context_and_buffers()
        else:
            make()
        self.contexts_remade += 1
        if self.profile.mesh_cell_m is not None:  # a new context holds the model's own meshes
            self._upload_coarse_meshes()
        if released:
            self.release_texture_pixels()

    def _scene(self, camera: str, width: int, height: int) -> int:
        """Update the context's scene for ``camera`` into a ``width`` x ``height`` buffer (grown
        if needed) and cull it as the profile says; returns the geoms culled."""
        mj, ctx = self._mj, self.ctx
        if width > ctx.con.offWidth or height > ctx.con.offHeight:
            ctx.update_offscreen_size(max(width, self.model.vis.global_.offwidth),
                                      max(height, self.model.vis.global_.offheight))
        ctx.cam.type = mj.mjtCamera.mjCAMERA_FIXED
        ctx.cam.fixedcamid = self.sim.model.camera_name2id(camera)
        mj.mjv_updateScene(self.model, self.data, ctx.vopt, ctx.pert, ctx.cam, mj.mjtCatBit.mjCAT_ALL, ctx.scn)
        return self._cull(ctx.scn, width, height) if self.profile.cull else 0

    def render_segmentation(self, camera: str, width: int, height: int | None = None) -> np.ndarray:
        """What each pixel of ``camera`` shows: (H, W, 2) int32 ``(objtype, objid)``, ``-1`` for none,
        rows bottom-up; what robosuite's ``MjSim.render(..., segmentation=True)`` returns, with the
        profile's culling (a geom outside the frustum colours no pixel, so the labels are the same;
        ``tests/sim/test_render.py`` compares them)."""
        height = width if height is None else height
        self.make_current()
        if self.profile == PROFILES["reference"] or not self.profile.cull:
            return self.sim.render(width, height, camera_name=camera, segmentation=True)
        mj, ctx = self._mj, self.ctx
        scn = ctx.scn
        self.segment_culled_geoms += self._scene(camera, width, height)
        viewport = mj.MjrRect(0, 0, width, height)
        scn.flags[mj.mjtRndFlag.mjRND_SEGMENT] = 1
        scn.flags[mj.mjtRndFlag.mjRND_IDCOLOR] = 1
        try:
            mj.mjr_render(viewport, scn, ctx.con)
        finally:
            scn.flags[mj.mjtRndFlag.mjRND_SEGMENT] = 0
            scn.flags[mj.mjtRndFlag.mjRND_IDCOLOR] = 0
        rgb = np.empty((height, width, 3), dtype=np.uint8)
        mj.mjr_readPixels(rgb=rgb, depth=None, viewport=viewport, con=ctx.con)
        # MuJoCo colours geom k of the scene with k + 1 (24 bits over R, G, B); 0 is the background
        seg = rgb[..., 0].astype(np.int64) + (rgb[..., 1].astype(np.int64) << 8) + (rgb[..., 2].astype(np.int64) << 16)
        seg[seg >= scn.ngeom + 1] = 0
        ids = np.full((scn.ngeom + 1, 2), -1, dtype=np.int32)
        for i in range(scn.ngeom):
            g = scn.geoms[i]
            if g.segid != -1:
                ids[g.segid + 1] = (g.objtype, g.objid)
        return ids[seg]

    def render(self, camera: str, width: int, height: int | None = None) -> np.ndarray:
        """One RGB frame from ``camera``, (H, W, 3) uint8, rows bottom-up as MuJoCo reads them."""
        height = width if height is None else height
        self.make_current()
        self.frames += 1
        if self.profile == PROFILES["reference"]:
            return self.sim.render(width, height, camera_name=camera)
        mj, ctx = self._mj, self.ctx
        culled = self._scene(camera, width, height)
        self.culled_geoms += culled
        self.drawn_geoms += ctx.scn.ngeom - culled
        viewport = mj.MjrRect(0, 0, width, height)
        mj.mjr_render(viewport, ctx.scn, ctx.con)
        rgb = np.empty((height, width, 3), dtype=np.uint8)
        mj.mjr_readPixels(rgb=rgb, depth=None, viewport=viewport, con=ctx.con)
        return rgb
