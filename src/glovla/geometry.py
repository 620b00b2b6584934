"""Rigid-body geometry, in one place: rotations, boxes, footprints and hulls in the floor plane.

The bottom layer of the package: numpy only, no simulator, no policy.

**Quaternion orders.** MuJoCo stores quaternions as (w, x, y, z); robosuite's and LIBERO's
observations (and openpi's LIBERO example) use (x, y, z, w). A :class:`Rotation` is made from,
and turned into, a 4-vector only through the adapters that name the order
(:meth:`Rotation.from_wxyz` / :meth:`Rotation.wxyz`, :meth:`Rotation.from_xyzw` /
:meth:`Rotation.xyzw`), so that a bare quaternion never crosses a module boundary without it.

**Exactness.** The conversions use the same floating-point operations as the code they replaced
(MuJoCo's ``mju_mat2Quat`` for matrices, the textbook formulas elsewhere), so observations,
expert actions and scene layouts are bit-for-bit what they were; unit-norm input is therefore not
re-normalized (a quaternion is normalized only when its norm is off by more than 1e-9).

Example::

    r = Rotation.about_z(math.pi / 2)
    r.apply([1.0, 0.0, 0.0])          # -> [0, 1, 0]
    (r * r.inverse()).isclose(Rotation.identity())
"""

from __future__ import annotations

import math

import numpy as np

_RENORM_TOL = 1e-9  # a quaternion whose norm is further than this from 1 is normalized on input


class Rotation:
    """A rotation of 3D space, stored as a unit quaternion q = (w, x, y, z); q and -q are equal.

    Composition is function composition: ``(a * b).apply(v) == a.apply(b.apply(v))``. Build one
    with the ``from_*`` / ``about_z`` constructors, not with the constructor.
    """

    __slots__ = ("_q",)

    def __init__(self, q_wxyz):
        q = np.array(q_wxyz, dtype=np.float64).reshape(4)
        if not np.all(np.isfinite(q)):
            raise ValueError(f"quaternion has non-finite values: {q.tolist()}")
        n = math.sqrt(float(q @ q))
        if n < 1e-12:
            raise ValueError("quaternion has zero norm")
        if abs(n - 1.0) > _RENORM_TOL:
            q = q / n
        q.setflags(write=False)
        self._q = q

    # ------------------------------------------------------------------ constructors
    @classmethod
    def identity(cls) -> "Rotation":
        return cls((1.0, 0.0, 0.0, 0.0))

    @classmethod
    def from_wxyz(cls, q) -> "Rotation":
        """From a quaternion (w, x, y, z), MuJoCo's order."""
        return cls(q)

    @classmethod
    def from_xyzw(cls, q) -> "Rotation":
        """From a quaternion (x, y, z, w), robosuite's and openpi's order."""
        x, y, z, w = np.asarray(q, dtype=np.float64).reshape(4)
        return cls((w, x, y, z))

    @classmethod
    def about_z(cls, yaw: float) -> "Rotation":
        """Rotation by ``yaw`` rad about the world z axis."""
        return cls((math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)))

    @classmethod
    def from_axis_angle(cls, axis, angle: float) -> "Rotation":
        """Rotation by ``angle`` rad about ``axis`` (any non-zero length)."""
        axis = np.asarray(axis, float) / np.linalg.norm(axis)
        return cls(np.r_[math.cos(angle / 2), math.sin(angle / 2) * axis])

    @classmethod
    def from_rotvec(cls, v) -> "Rotation":
        """From a rotation vector (axis times angle), rad."""
        v = np.asarray(v, dtype=np.float64).reshape(3)
        angle = float(np.linalg.norm(v))
        if angle < 1e-12:
            return cls.identity()
        return cls.from_axis_angle(v, angle)

    @classmethod
    def from_matrix(cls, m) -> "Rotation":
        """From a rotation matrix (3, 3); the same operations as MuJoCo's ``mju_mat2Quat``."""
        m = np.asarray(m, dtype=np.float64).reshape(9)
        q = [0.0, 0.0, 0.0, 0.0]
        if m[0] + m[4] + m[8] > 0:
            q[0] = 0.5 * math.sqrt(1 + m[0] + m[4] + m[8])
            q[1] = 0.25 * (m[7] - m[5]) / q[0]
            q[2] = 0.25 * (m[2] - m[6]) / q[0]
            q[3] = 0.25 * (m[3] - m[1]) / q[0]
        elif m[0] > m[4] and m[0] > m[8]:
            q[1] = 0.5 * math.sqrt(1 + m[0] - m[4] - m[8])
            q[0] = 0.25 * (m[7] - m[5]) / q[1]
            q[2] = 0.25 * (m[1] + m[3]) / q[1]
            q[3] = 0.25 * (m[2] + m[6]) / q[1]
        elif m[4] > m[8]:
            q[2] = 0.5 * math.sqrt(1 - m[0] + m[4] - m[8])
            q[0] = 0.25 * (m[2] - m[6]) / q[2]
            q[1] = 0.25 * (m[1] + m[3]) / q[2]
            q[3] = 0.25 * (m[5] + m[7]) / q[2]
        else:
            q[3] = 0.5 * math.sqrt(1 - m[0] - m[4] + m[8])
            q[0] = 0.25 * (m[3] - m[1]) / q[3]
            q[1] = 0.25 * (m[2] + m[6]) / q[3]
            q[2] = 0.25 * (m[5] + m[7]) / q[3]
        norm = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
        if abs(norm - 1) > 1e-15:  # as mju_normalize4
            inv = 1 / norm
            q = [c * inv for c in q]
        return cls(q)

    # ------------------------------------------------------------------ conversions
    def wxyz(self) -> np.ndarray:
        """Quaternion (w, x, y, z), (4,); a copy."""
        return self._q.copy()

    def xyzw(self, canonical: bool = False) -> np.ndarray:
        """Quaternion (x, y, z, w), (4,); with ``canonical``, the sign that makes w >= 0."""
        w, x, y, z = self._q
        q = np.array([x, y, z, w])
        return -q if canonical and q[3] < 0 else q

    def matrix(self) -> np.ndarray:
        """Rotation matrix (3, 3)."""
        w, x, y, z = self._q
        return np.array(
            [
                [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
            ]
        )

    def rotvec(self) -> np.ndarray:
        """Rotation vector (axis times angle), (3,) rad, angle in [0, pi].

        The formula of openpi's LIBERO example (``quat2axisangle``) on the quaternion with w >= 0.
        """
        return axis_angle_from_xyzw(self.xyzw(canonical=True))

    def yaw(self) -> float:
        """Heading of the rotated x axis in the floor plane, rad (atan2 of the matrix's first column)."""
        w, x, y, z = self._q
        return math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))

    # ------------------------------------------------------------------ group
    def __mul__(self, other: "Rotation") -> "Rotation":
        """Composition (Hamilton product): apply ``other`` first, then ``self``."""
        if not isinstance(other, Rotation):
            return NotImplemented
        w1, x1, y1, z1 = self._q
        w2, x2, y2, z2 = other._q
        return Rotation((
            w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
            w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
            w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
        ))

    def inverse(self) -> "Rotation":
        w, x, y, z = self._q
        return Rotation((w, -x, -y, -z))

    def apply(self, v) -> np.ndarray:
        """Rotate vectors ``v``, (3,) or (N, 3)."""
        v = np.asarray(v, dtype=np.float64)
        return v @ self.matrix().T

    def angle_to(self, other: "Rotation") -> float:
        """Angle of the rotation taking ``self`` to ``other``, rad in [0, pi]."""
        d = (self.inverse() * other)._q  # atan2, not acos: accurate near 0
        return 2.0 * math.atan2(float(np.linalg.norm(d[1:])), abs(float(d[0])))

    def isclose(self, other: "Rotation", atol: float = 1e-9) -> bool:
        """Same rotation within ``atol`` rad (q and -q are the same rotation)."""
        return self.angle_to(other) <= atol

    def __repr__(self) -> str:
        return f"Rotation(wxyz={np.round(self._q, 6).tolist()})"


def quat_mul_wxyz(a, b) -> np.ndarray:
    """Hamilton product of two (w, x, y, z) quaternions as stored, (4,); no normalization.

    For composing quaternions read from MuJoCo's state (``qpos``), which may be off unit length by
    ~1e-8 (LIBERO's object sampler): the result keeps their exact values, so scene layouts built
    from them stay bit-for-bit what they were. Elsewhere use :class:`Rotation`.
    """
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return np.array([
        w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
        w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
        w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
        w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
    ])


def axis_angle_from_xyzw(quat_xyzw) -> np.ndarray:
    """Unit quaternion (x, y, z, w) -> axis-angle (3,) rad, as openpi's LIBERO example computes it.

    No sign canonicalization (a quaternion with w < 0 gives an angle above pi), exactly as the
    formula used for the policies' proprioceptive state.
    """
    q = np.asarray(quat_xyzw, dtype=np.float64).copy()
    w = float(np.clip(q[3], -1.0, 1.0))
    den = math.sqrt(max(1.0 - w * w, 0.0))
    if math.isclose(den, 0.0, abs_tol=1e-12):
        return np.zeros(3)
    return q[:3] * 2.0 * math.acos(w) / den


def rot_z(angle: float) -> np.ndarray:
    """Rotation matrix (3, 3) by ``angle`` rad about z (cos/sin directly, no quaternion)."""
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rotvec_between(r_target: np.ndarray, r_cur: np.ndarray) -> np.ndarray:
    """World-frame rotation vector (3,) rad of the rotation taking matrix ``r_cur`` to ``r_target``.

    Zero below 1e-6 rad (the axis is then undefined).
    """
    r = r_target @ r_cur.T
    cos = np.clip((np.trace(r) - 1.0) / 2.0, -1.0, 1.0)
    angle = float(np.arccos(cos))
    if angle < 1e-6:
        return np.zeros(3)
    axis = np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]]) / (2.0 * np.sin(angle))
    return axis * angle


# ---------------------------------------------------------------------------------- floor plane
def xy_box_distance(p: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> float:
    """Distance in xy from point ``p`` to the axis-aligned box [lo, hi] (0 inside), m."""
    d = np.maximum(np.maximum(lo[:2] - p[:2], p[:2] - hi[:2]), 0.0)
    return float(np.linalg.norm(d))


def segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    """Distance from point ``p`` to segment ``ab`` in the plane, m."""
    ab = b - a
    den = float(ab @ ab)
    s = 0.0 if den < 1e-12 else float(np.clip((p - a) @ ab / den, 0.0, 1.0))
    return float(np.linalg.norm(p - (a + s * ab)))


def footprint_of(points_xy: np.ndarray) -> tuple[np.ndarray, float]:
    """Centre (2,) and radius (m) of the circle around ``points_xy`` centred on their xy box."""
    lo, hi = points_xy.min(axis=0), points_xy.max(axis=0)
    c = (lo + hi) / 2
    return c, float(np.linalg.norm(points_xy - c, axis=1).max())


def convex_hull(points_xy: np.ndarray) -> np.ndarray:
    """Vertices (K, 2) of the convex hull of ``points_xy``, counter-clockwise (monotone chain)."""
    pts = np.unique(np.round(np.asarray(points_xy, dtype=float), 9), axis=0)
    if len(pts) < 3:
        return pts

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    def chain(seq):
        out: list = []
        for p in seq:
            while len(out) >= 2 and cross(out[-2], out[-1], p) <= 0:
                out.pop()
            out.append(p)
        return out[:-1]

    return np.array(chain(pts) + chain(pts[::-1]))


def hull_boundary(hull: np.ndarray, step: float = 0.002) -> np.ndarray:
    """Points every ``step`` m along the closed polygon ``hull`` (K, 2), its vertices included."""
    out = []
    for a, b in zip(hull, np.roll(hull, -1, axis=0)):
        n = max(1, int(np.ceil(np.linalg.norm(b - a) / step)))
        out.append(a + np.linspace(0.0, 1.0, n, endpoint=False)[:, None] * (b - a))
    return np.concatenate(out, axis=0)


def inside_convex(hull: np.ndarray, p: np.ndarray) -> bool:
    """Whether ``p`` lies in the counter-clockwise convex polygon ``hull`` (boundary included)."""
    if len(hull) < 3:
        return False
    e = np.roll(hull, -1, axis=0) - hull
    d = p - hull
    return bool(np.all(e[:, 0] * d[:, 1] - e[:, 1] * d[:, 0] >= -1e-12))


RADIAL_BINS = 72  #: radial footprint resolution: 5 deg
RADIAL_SMOOTH_BINS = 6  #: an extent is the largest within +-30 deg of the direction asked


def radial_profile(points_xy: np.ndarray, center: np.ndarray) -> np.ndarray:
    """Extent of a footprint from ``center`` per direction, (72,) m, smoothed over +-30 deg.

    A mug is a disc plus a handle on one side: its circle is the handle's, but in most directions
    it ends at the disc. Checking the extent toward each neighbour packs such objects much tighter
    than circles, still conservatively (the +-30 deg window covers parts that stick out obliquely).

    The extent is measured to the boundary of the points' convex hull, sampled every 2 mm, not to
    the points themselves: a box geom gives only its corners, and a thin box measured at its four
    corners would have no extent across its faces. A ``center`` outside the hull (a shape no radial
    profile describes) gets its circle in every direction.
    """
    center = np.asarray(center, dtype=float)
    hull = convex_hull(points_xy)
    if not inside_convex(hull, center):
        radius = float(np.linalg.norm(np.asarray(points_xy) - center, axis=1).max())
        return np.full(RADIAL_BINS, radius)
    d = hull_boundary(hull) - center
    ang = np.mod(np.arctan2(d[:, 1], d[:, 0]), 2 * np.pi)
    idx = np.minimum((ang / (2 * np.pi) * RADIAL_BINS).astype(int), RADIAL_BINS - 1)
    r = np.zeros(RADIAL_BINS)
    np.maximum.at(r, idx, np.linalg.norm(d, axis=1))
    k = np.arange(-RADIAL_SMOOTH_BINS, RADIAL_SMOOTH_BINS + 1)
    return np.array([r[(i + k) % RADIAL_BINS].max() for i in range(RADIAL_BINS)])


def rotation_2d(angle: float) -> np.ndarray:
    """Rotation matrix (2, 2) by ``angle`` rad in the floor plane."""
    return np.array([[math.cos(angle), -math.sin(angle)], [math.sin(angle), math.cos(angle)]])


# ---------------------------------------------------------------------------------- cameras
#: MuJoCo's camera frame (x right, y up, looking along -z) -> OpenCV's (x right, y down, z forward).
MUJOCO_TO_OPENCV = np.diag([1.0, -1.0, -1.0])


def pinhole_intrinsics(fovy_deg: float, width: int, height: int) -> np.ndarray:
    """Pinhole intrinsics (3, 3) of a MuJoCo camera with vertical field of view ``fovy_deg``
    (square pixels, principal point at the image center; pixel (u, v) = (column, row), rows top-down)."""
    f = 0.5 * height / np.tan(np.radians(fovy_deg) / 2)
    return np.array([[f, 0.0, width / 2], [0.0, f, height / 2], [0.0, 0.0, 1.0]])


def camera_to_world(cam_xpos, cam_xmat) -> np.ndarray:
    """(4, 4) pose of the OpenCV camera frame in the world, from MuJoCo's ``cam_xpos`` (3,) and ``cam_xmat`` (9,)."""
    t = np.eye(4)
    t[:3, :3] = np.asarray(cam_xmat, dtype=np.float64).reshape(3, 3) @ MUJOCO_TO_OPENCV
    t[:3, 3] = np.asarray(cam_xpos, dtype=np.float64)
    return t


def basket_slots(n: int, spacing: float) -> np.ndarray:
    """Place points of ``n`` objects relative to the basket center, (n, 2) m in world xy: along
    world y, ``spacing`` apart and centred on the basket (``n = 1``: the centre itself)."""
    if n < 1 or not (spacing >= 0):
        raise ValueError(f"basket_slots: n >= 1 and spacing >= 0, got n={n}, spacing={spacing}")
    return np.stack([np.zeros(n), (np.arange(n) - (n - 1) / 2.0) * spacing], axis=1)
