"""What a build gives back: MuJoCo's spec of the last compiled XML (on a literal model)."""

import ctypes
import sys

import mujoco
import numpy as np
import pytest

from glovla.sim import SimConfig
from glovla.sim.memory import free_last_xml, trim_heap


def _mesh_xml(n: int) -> str:
    """A model with one mesh of ``n`` vertices written inline (the spec keeps them as parsed)."""
    rng = np.random.default_rng(0)
    verts = " ".join(f"{v:.6f}" for v in rng.uniform(-0.1, 0.1, size=3 * n))
    return (f'<mujoco><asset><mesh name="m" vertex="{verts}"/></asset>'
            f'<worldbody><geom type="mesh" mesh="m"/></worldbody></mujoco>')


class _MallInfo2(ctypes.Structure):
    _fields_ = [(n, ctypes.c_size_t) for n in
                "arena ordblks smblks hblks hblkhd usmblks fsmblks uordblks fordblks keepcost".split()]


def _heap_in_use() -> int:
    libc = ctypes.CDLL("libc.so.6")
    libc.mallinfo2.restype = _MallInfo2
    info = libc.mallinfo2()
    return info.uordblks + info.hblkhd  # bytes allocated: small blocks and mmapped ones


def test_free_last_xml_drops_the_compilers_spec_and_the_saver_then_refuses(tmp_path):
    model = mujoco.MjModel.from_xml_string(_mesh_xml(10))
    mujoco.mj_saveLastXML(str(tmp_path / "kept.xml"), model)  # kept after a compile
    assert (tmp_path / "kept.xml").read_text().count("<mesh") == 1
    assert free_last_xml()
    with pytest.raises(mujoco.FatalError, match="No XML model loaded"):
        mujoco.mj_saveLastXML(str(tmp_path / "freed.xml"), model)
    assert free_last_xml()  # nothing kept: a no-op
    assert model.nmeshvert > 0  # the model itself is untouched


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="glibc's mallinfo2")
def test_free_last_xml_gives_back_the_memory_of_the_parsed_model():
    n = 200_000  # vertices: 2.4 MB as float32, the spec holds them (and more) after the compile
    model = mujoco.MjModel.from_xml_string(_mesh_xml(n))
    del model
    trim_heap()
    kept = _heap_in_use()
    free_last_xml()
    freed = kept - _heap_in_use()
    assert freed > 3 * n * 4, f"only {freed} bytes freed"


def test_the_spec_is_freed_by_default_and_kept_on_request():
    assert SimConfig().keep_last_xml is False
    assert SimConfig(keep_last_xml=True).keep_last_xml is True
