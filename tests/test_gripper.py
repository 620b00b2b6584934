import numpy as np
import pytest

from glovla.gripper import aperture, commanded_open, libero_to_paper, observed_open, paper_to_libero


def test_libero_open_is_paper_one_and_close_is_zero():
    assert libero_to_paper(-1.0) == 1.0
    assert libero_to_paper(1.0) == 0.0
    assert libero_to_paper(0.0) == 0.5


def test_conversion_round_trips_on_arrays():
    a = np.array([-1.0, -0.2, 0.0, 0.7, 1.0])
    np.testing.assert_allclose(paper_to_libero(libero_to_paper(a)), a)
    np.testing.assert_allclose(libero_to_paper(a), [1.0, 0.6, 0.5, 0.15, 0.0])


def test_commanded_open_is_strictly_above_one_half():
    np.testing.assert_array_equal(commanded_open([1.0, 0.51, 0.5, 0.0]), [True, True, False, False])


def test_observed_open_uses_the_larger_finger_and_includes_two_centimetres():
    q = np.array([[0.04, -0.04], [0.02, -0.001], [0.0199, -0.0199], [0.001, -0.0005]])
    np.testing.assert_allclose(aperture(q), [0.04, 0.02, 0.0199, 0.001])
    np.testing.assert_array_equal(observed_open(q), [True, True, False, False])


def test_aperture_rejects_wrong_finger_count():
    with pytest.raises(ValueError, match="trailing axis of 2"):
        aperture([0.1, 0.2, 0.3])
