"""glovla.geometry: the rotation type on group axioms and known rotations, its quaternion-order
adapters, bit-identity with MuJoCo's conversion, and the floor-plane helpers."""

import math

import numpy as np
import pytest

from glovla.geometry import (
    Rotation,
    axis_angle_from_xyzw,
    footprint_of,
    inside_convex,
    rot_z,
    rotvec_between,
    segment_distance,
    xy_box_distance,
)


def _random_rotations(n, seed=0):
    rng = np.random.default_rng(seed)
    return [Rotation.from_wxyz(q / np.linalg.norm(q)) for q in rng.normal(size=(n, 4))]


def test_composition_is_associative_and_matches_matrix_products():
    a, b, c = _random_rotations(3)
    assert ((a * b) * c).isclose(a * (b * c))
    np.testing.assert_allclose((a * b).matrix(), a.matrix() @ b.matrix(), atol=1e-12)
    v = np.array([0.3, -1.2, 0.5])
    np.testing.assert_allclose((a * b).apply(v), a.apply(b.apply(v)), atol=1e-12)


def test_identity_and_inverse():
    e = Rotation.identity()
    for r in _random_rotations(20, seed=1):
        assert (r * e).isclose(r) and (e * r).isclose(r)
        assert (r * r.inverse()).isclose(e) and (r.inverse() * r).isclose(e)
        np.testing.assert_allclose(r.matrix() @ r.matrix().T, np.eye(3), atol=1e-12)
        assert np.linalg.det(r.matrix()) == pytest.approx(1.0)


def test_q_and_minus_q_are_the_same_rotation_but_others_are_not():
    r = _random_rotations(1, seed=2)[0]
    assert Rotation.from_wxyz(-r.wxyz()).isclose(r)
    assert not r.isclose(r * Rotation.about_z(1e-3))
    assert r.angle_to(r * Rotation.about_z(0.25)) == pytest.approx(0.25)


def test_quaternion_orders_round_trip_and_differ():
    q_wxyz = np.array([0.5, 0.5, -0.5, 0.5])
    r = Rotation.from_wxyz(q_wxyz)
    np.testing.assert_array_equal(r.wxyz(), q_wxyz)
    np.testing.assert_array_equal(r.xyzw(), [0.5, -0.5, 0.5, 0.5])
    assert Rotation.from_xyzw(r.xyzw()).isclose(r)
    assert not Rotation.from_xyzw(q_wxyz).isclose(r)  # reading one order as the other is wrong
    np.testing.assert_array_equal(Rotation.from_wxyz([-1.0, 0, 0, 0]).xyzw(canonical=True), [0, 0, 0, 1.0])


def test_known_rotations():
    r = Rotation.about_z(math.pi / 2)
    np.testing.assert_allclose(r.apply([1.0, 0.0, 0.0]), [0.0, 1.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(r.matrix(), rot_z(math.pi / 2), atol=1e-15)
    assert r.yaw() == pytest.approx(math.pi / 2)
    np.testing.assert_allclose(r.rotvec(), [0, 0, math.pi / 2], atol=1e-12)
    x = Rotation.from_axis_angle([2.0, 0, 0], math.pi)  # axis of any length
    np.testing.assert_allclose(x.apply([0, 1.0, 0]), [0, -1.0, 0], atol=1e-12)


def test_rotvec_round_trips_and_rotvec_between_inverts_it():
    for r in _random_rotations(20, seed=3):
        v = r.rotvec()
        assert np.linalg.norm(v) <= math.pi + 1e-12
        assert Rotation.from_rotvec(v).isclose(r, atol=1e-9)
        np.testing.assert_allclose(rotvec_between(r.matrix(), np.eye(3)), v, atol=1e-7)
    np.testing.assert_array_equal(Rotation.from_rotvec([0, 0, 0]).wxyz(), [1, 0, 0, 0])
    np.testing.assert_array_equal(rotvec_between(np.eye(3), np.eye(3)), np.zeros(3))


def test_from_matrix_is_bit_identical_to_mujoco():
    mujoco = pytest.importorskip("mujoco")
    rots = _random_rotations(500, seed=4) + [Rotation.about_z(a) for a in (0.0, math.pi, -math.pi / 2)]
    rots += [Rotation.from_axis_angle(ax, math.pi) for ax in np.eye(3)]  # every branch of Shepperd's method
    for r in rots:
        m = np.zeros(9)
        mujoco.mju_quat2Mat(m, r.wxyz())
        ref = np.zeros(4)
        mujoco.mju_mat2Quat(ref, m)
        np.testing.assert_array_equal(Rotation.from_matrix(m.reshape(3, 3)).wxyz(), ref)


def test_input_is_normalized_only_when_it_is_not_unit():
    r = Rotation.from_wxyz([2.0, 0, 0, 0])
    np.testing.assert_array_equal(r.wxyz(), [1.0, 0, 0, 0])
    q = np.array([0.5, 0.5, 0.5, 0.5 + 1e-12])  # unit within 1e-9: kept as given (exact conversions)
    np.testing.assert_array_equal(Rotation.from_wxyz(q).wxyz(), q)
    with pytest.raises(ValueError, match="zero norm"):
        Rotation.from_wxyz([0, 0, 0, 0])
    with pytest.raises(ValueError, match="non-finite"):
        Rotation.from_wxyz([np.nan, 0, 0, 1])


def test_openpi_axis_angle_formula_keeps_its_sign_convention():
    s = math.sqrt(0.5)
    np.testing.assert_allclose(axis_angle_from_xyzw([0, 0, s, s]), [0, 0, math.pi / 2], atol=1e-12)
    # w < 0: not canonicalized, the angle exceeds pi (the same rotation as +pi/2 about z)
    np.testing.assert_allclose(axis_angle_from_xyzw([0, 0, -s, -s]), [0, 0, -3 * math.pi / 2], atol=1e-12)
    np.testing.assert_array_equal(axis_angle_from_xyzw([0, 0, 0, 1]), np.zeros(3))


def test_floor_plane_helpers():
    assert xy_box_distance(np.array([2.0, 0.5]), np.array([0, 0, 0]), np.array([1.0, 1.0, 1.0])) == 1.0
    assert xy_box_distance(np.array([0.5, 0.5]), np.array([0, 0, 0]), np.array([1.0, 1.0, 1.0])) == 0.0
    assert segment_distance(np.array([0.0, 1.0]), np.array([-1.0, 0.0]), np.array([1.0, 0.0])) == 1.0
    c, r = footprint_of(np.array([[0.0, 0.0], [2.0, 0.0], [1.0, 1.0]]))
    np.testing.assert_array_equal(c, [1.0, 0.5])
    assert r == pytest.approx(math.hypot(1.0, 0.5))
    square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    assert inside_convex(square, np.array([0.5, 0.5])) and not inside_convex(square, np.array([1.5, 0.5]))
