"""What a simulator process keeps after a scene build: render buffers sized to need, no compiler
spec, no freed heap.

:func:`fit_render_buffers` runs on the compiled model before robosuite makes its render context
(``SimConfig.fit_render_buffers``). MuJoCo sizes a context's offscreen framebuffer from
``vis.global_.offwidth/offheight`` (LIBERO's models: 640 x 480, 4 samples) and its shadow map from
``vis.quality.shadowsize`` (4096 px, a 64 MiB depth texture) even when no light casts shadows,
which none of LIBERO-Object's does. The framebuffer is set to the camera size (robosuite grows it
when a larger frame is asked for) and the shadow map to 1 px while no light casts shadows;
:class:`glovla.sim.render.FrameRenderer` makes a context with the full map before drawing as soon
as one does (LIBERO-Plus's light variants switch shadows on). Frames are the same either way
(``tests/sim/test_render.py``); a worker 23-82 MiB smaller over ``benchmarks/worker_memory.py``'s
builds (ad hoc, one butter hard-03 build made again each way: 45 MiB the framebuffer, 63 MiB the
shadow map).

Two process-wide calls that :meth:`glovla.sim.env.LiberoSim._build` makes once the model is
compiled and its render context made:

- :func:`free_last_xml`: MuJoCo keeps the spec of the last XML model it compiled (parsed
  elements and decoded assets) so that ``mj_saveLastXML`` can write it back; robosuite's
  ``MjModel.get_xml()`` is that call. For a LIBERO-Object scene it is ~230 MiB, held until the
  next compile replaces it (``benchmarks/worker_memory.py``). Nothing in a rollout reads it.
- :func:`trim_heap`: glibc's ``malloc_trim``, the build's freed heap pages back to the OS.
"""

from __future__ import annotations

import ctypes
import functools
import glob
import os

import numpy as np

#: the shadow map, px, of a model none of whose lights casts shadows (MuJoCo allocates one anyway)
SHADOWLESS_MAP_PX = 1


def fit_render_buffers(model, image_px: int) -> int | None:
    """Size the buffers of the render context about to be made for ``model`` (an ``mjModel``) to
    what is drawn: the offscreen framebuffer ``image_px`` square (not larger than the model's),
    and the shadow map :data:`SHADOWLESS_MAP_PX` if no light casts shadows.

    Returns the shadow map size to make a context with once a light casts shadows (``None``:
    the model's map was left as it was).
    """
    g = model.vis.global_
    g.offwidth, g.offheight = min(int(g.offwidth), int(image_px)), min(int(g.offheight), int(image_px))
    q = model.vis.quality
    if np.any(model.light_castshadow) or int(q.shadowsize) <= SHADOWLESS_MAP_PX:
        return None
    full, q.shadowsize = int(q.shadowsize), SHADOWLESS_MAP_PX
    return full


@functools.cache
def _libmujoco() -> ctypes.CDLL | None:
    """The MuJoCo library the ``mujoco`` package loaded (``None`` if it cannot be found)."""
    import mujoco

    found = sorted(glob.glob(os.path.join(os.path.dirname(mujoco.__file__), "libmujoco.so*")))
    if not found:  # pragma: no cover - a build of the bindings that links MuJoCo elsewhere
        return None
    lib = ctypes.CDLL(found[0])  # the already loaded library: the same handle and globals
    lib.mj_freeLastXML.restype = None
    lib.mj_freeLastXML.argtypes = []
    return lib


def free_last_xml() -> bool:
    """Free the spec MuJoCo keeps of the last XML it compiled (``mj_freeLastXML``).

    After it, ``mj_saveLastXML`` (robosuite's ``MjModel.get_xml()``) raises ``mujoco.FatalError``
    "No XML model loaded" until the next compile. Calling it with nothing kept does nothing.
    Returns whether the call was made (``False``: the library was not found).
    """
    lib = _libmujoco()
    if lib is None:  # pragma: no cover
        return False
    lib.mj_freeLastXML()
    return True


def trim_heap() -> None:
    """Return freed heap pages to the OS (glibc ``malloc_trim``; a no-op elsewhere).

    A LIBERO build allocates and frees hundreds of MB (model compile, texture decoding); without
    this a process kept 100-480 MB more resident after each build (``benchmarks/worker_memory.py``,
    11 builds: 1.69-2.91 GB untrimmed, 1.60-2.57 GB trimmed).
    """
    try:
        ctypes.CDLL("libc.so.6").malloc_trim(0)
    except (OSError, AttributeError):  # pragma: no cover - not glibc
        pass
