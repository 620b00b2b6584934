"""LIBERO-Plus's wheel read as data: variant list, BDDL, layout states (allow-listed unpickling), arm poses."""

import io
import pickle
import zipfile

import numpy as np
import pytest

from glovla.liberoplus.data import DEFAULT_ARM_QPOS, LiberoPlusData, LiberoPlusDataError, _qpos_table, load_array_pickle

B = "pick_up_the_alphabet_soup_and_place_it_in_the_basket"


def test_a_pickled_array_loads_plain_and_from_a_torch_style_zip():
    arr = np.arange(6, dtype=np.float64).reshape(2, 3)
    raw = pickle.dumps(arr, protocol=2)
    np.testing.assert_array_equal(load_array_pickle(raw), arr)
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as z:
        z.writestr("state/data.pkl", raw)
        z.writestr("state/version", "3")
    np.testing.assert_array_equal(load_array_pickle(buf.getvalue()), arr)


class _Evil:
    def __reduce__(self):
        import os

        return (os.system, ("echo pwned",))


def test_anything_but_a_numpy_array_is_refused():
    with pytest.raises(LiberoPlusDataError, match="refusing posix.system|refusing os.system|refusing nt.system"):
        load_array_pickle(pickle.dumps(_Evil()))
    with pytest.raises(LiberoPlusDataError, match="not a numeric array|refusing"):
        load_array_pickle(pickle.dumps({"a": 1}))


def test_arm_poses_are_read_from_class_literals_without_running_them():
    src = '''
import numpy as np
class OnTheGroundPanda(object):
    @property
    def init_qpos(self):
        return np.array([0, 1, 2, 3, 4, 5, 6])
class OnTheGroundPanda7(OnTheGroundPanda):
    @property
    def init_qpos(self):
        return np.array([ 0.5, -0.25,  0.0, -2.0, 0.125, 2.0, 0.75])
raise SystemExit("never executed")
'''
    assert _qpos_table(src) == {7: (0.5, -0.25, 0.0, -2.0, 0.125, 2.0, 0.75)}


def test_a_missing_wheel_says_how_to_fetch_it(tmp_path):
    with pytest.raises(LiberoPlusDataError, match="glovla plus fetch"):
        LiberoPlusData(tmp_path / "nope.whl")
    bad = tmp_path / "bad.whl"
    bad.write_bytes(b"not a zip")
    with pytest.raises(LiberoPlusDataError, match="not a wheel"):
        LiberoPlusData(bad)


def test_the_wheel_holds_what_the_exact_axes_need(plus_data):
    names = plus_data.variant_names("libero_object")
    assert len(names) == 2518 and names[0].startswith("pick_up_the_")
    assert "(:language" in plus_data.bddl("libero_object", B + "_language_2")
    state = plus_data.layout_state("libero_object", B + "_level1_sample1")
    assert state.shape == (110,)  # time + qpos + qvel of the alphabet-soup scene
    np.testing.assert_allclose(state[1:8], DEFAULT_ARM_QPOS, atol=1e-8)  # the arm at LIBERO's default pose
    poses = plus_data.arm_poses()
    assert sorted(poses) == list(range(1, 501))
    # LIBERO-Plus's poses: the default pose plus a unit direction times 0.1 (1-100) ... 0.5 rad (401-500)
    for n, radius in ((1, 0.1), (150, 0.2), (499, 0.5)):
        assert np.linalg.norm(plus_data.arm_pose(n) - np.asarray(DEFAULT_ARM_QPOS)) == pytest.approx(radius, abs=1e-6)
    with pytest.raises(LiberoPlusDataError, match="not in LIBERO-Plus's table"):
        plus_data.arm_pose(501)
    with pytest.raises(LiberoPlusDataError, match="no suite"):
        plus_data.variant_names("libero_nope")
