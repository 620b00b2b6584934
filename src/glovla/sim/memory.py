"""What a simulator process gives back after a scene build: the compiler's spec, freed heap.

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
