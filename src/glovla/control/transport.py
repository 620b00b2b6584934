"""The transport controller of Sec. III-C (Eqs. 7-9) and the coverage bound of Sec. III-D (Eq. 12).

Positions are world-frame (3,) arrays in meters. Actions are LIBERO OSC_POSE (7,) arrays: three
normalized position deltas in [-1, 1], three rotation deltas (always zero here) and the gripper
(-1 open, +1 close, converted from the paper's g by :func:`glovla.gripper.paper_to_libero`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from glovla.constants import ACTION_DIM, OSC_POS_SCALE_M
from glovla.gripper import paper_to_libero

#: ``TransportConfig.planner`` values
PLANNERS = ("straight", "clearance")
#: ``TransportConfig.handoff`` values
HANDOFFS = ("fixed", "clearance")
#: ``TransportConfig.place_height`` values
PLACE_HEIGHTS = ("fixed", "release", "release_estimated")
#: How local recovery tells a failed grasp (``TransportConfig.grasp_check``).
GRASP_CHECKS = ("budget", "closed")


@dataclass(frozen=True)
class TransportConfig:
    """Spatial parameters, gains and step budgets of the transport controller and switching policy.

    Defaults (chosen on our scripted demos, see the README): z_g = 0.12 m puts the grasp handoff in
    the middle of the demos' hover band above the object (the local grasp policy was brittle at
    z_g = 0.10 m, the band's lower edge); z_p = 0.18 m carries tall objects clear of the basket rim;
    epsilon = 0.01 m hands off nearly at rest (at 0.02 m the arm still moved ~0.8 cm per step and
    the grasp policy, which cannot see velocity, overshot: tomato sauce 3/10 -> 10/10 at 0.01 m).
    Both satisfy the coverage condition of Eq. 12 with eta = 0 for r_o = r_b = 0.20 m:
    epsilon + z_g = 0.13 m and epsilon + z_p = 0.19 m. The learned modes' budgets are at least
    twice the slowest demonstration of the mode (:mod:`glovla.control.budgets`; ``glovla extract``
    prints them for any demo set). On 100 of the shipped policies' training demos (10 per task)
    the expert took at most 41 steps from t_g^0 to the lift and 85 from t_p^0 to success, so
    N_grasp = 100 >= 82 and N_place = 170. (N_place was 60: orange juice's carton can hang on an
    open finger pad for up to ~60 steps after the release, and the place budget ran out first.)

    Attributes:
        rho_o: horizontal grasp-approach offset from the object center, (x, y) m.
        z_g: grasp approach height above the object center, m. delta_o = (rho_o, z_g).
        rho_b: horizontal placement offset from the basket center, (x, y) m.
        z_p: place approach height above the basket center, m. delta_b = (rho_b, z_p).
        epsilon: handoff tolerance epsilon_o = epsilon_b, m (Eq. 9).
        K_p: proportional gain, dimensionless (Eq. 8).
        S: robosuite OSC output scale, m per unit command (Eq. 8).
        N_app, N_grasp, N_trans, N_place: step budgets N_m of the four modes (Eq. 11).
        lift_margin: the object counts as lifted once raised this far above its resting height, m.
        n_act: actions executed from each learned-policy chunk before re-querying.
        recovery: retries K of a failed local phase within the episode (0, the paper's switching
            policy, gives up on a spent budget; see :class:`glovla.control.switching.HybridPolicy`).
        grasp_check: how recovery tells that a grasp failed: ``budget`` (the grasp budget spent
            without a lift) or ``closed`` (that, or sooner: the fingers closed on nothing,
            :data:`glovla.constants.EMPTY_GRASP_APERTURE_M`, for
            :data:`glovla.constants.EMPTY_GRASP_STEPS` steps without a lift). Read only when
            ``recovery`` > 0.
        retry_z_g: the grasp handoff's height above the object on a re-approach (a retry into
            app), m (None: z_g again). Read only when ``recovery`` > 0; 0.08 m was tried and
            recovered fewer grasps than z_g (docs/results/recovery/).
        planner: what the controller's law aims at: ``straight`` (the handoff point itself, the
            paper's Eq. 8) or ``clearance`` (waypoints over the obstacles on the way,
            :mod:`glovla.control.planning`; beyond the paper).
        handoff: how rho_o is chosen: ``fixed`` (the paper's fixed offset, Eq. 7) or ``clearance``
            (rho_o plus a lateral shift that keeps the open fingertips off the target's neighbours,
            chosen once per approach, :mod:`glovla.control.handoff`; beyond the paper).
        place_height: how z_p is chosen: ``fixed`` (Eq. 7) or ``release`` (at least high enough
            that the carried object's bottom is the expert's release clearance above the basket
            rim, measured once per transport from the simulator's boxes,
            :func:`glovla.control.handoff.release_height`; beyond the paper) or
            ``release_estimated`` (the same height from the estimated centers, the hand's height
            and ``support_z``, no boxes: :func:`glovla.control.handoff.release_height_estimated`).
        support_z: height of the plane the objects and the basket stand on, m (LIBERO-Object's
            floor: 0); read by ``place_height="release_estimated"`` only.
    """

    rho_o: tuple[float, float] = (0.0, 0.0)
    z_g: float = 0.12
    rho_b: tuple[float, float] = (0.0, 0.0)
    z_p: float = 0.18
    epsilon: float = 0.01
    K_p: float = 1.0
    S: float = OSC_POS_SCALE_M
    N_app: int = 120
    N_grasp: int = 100
    N_trans: int = 120
    N_place: int = 170
    lift_margin: float = 0.05
    n_act: int = 8
    recovery: int = 0
    grasp_check: str = "budget"
    retry_z_g: float | None = None
    planner: str = "straight"
    handoff: str = "fixed"
    place_height: str = "fixed"
    support_z: float = 0.0

    def __post_init__(self):
        for name in ("rho_o", "rho_b"):
            value = getattr(self, name)
            if len(value) != 2 or not all(math.isfinite(v) for v in value):
                raise ValueError(f"TransportConfig.{name} must be two finite floats (x, y), m; got {value!r}")
        for name in ("z_g", "z_p"):
            if not math.isfinite(getattr(self, name)):
                raise ValueError(f"TransportConfig.{name} must be finite, got {getattr(self, name)!r}")
        for name in ("epsilon", "K_p", "S", "lift_margin"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"TransportConfig.{name} must be finite and > 0, got {value!r}")
        for name in ("N_app", "N_grasp", "N_trans", "N_place", "n_act"):
            value = getattr(self, name)
            if not (isinstance(value, int) and value >= 1):
                raise ValueError(f"TransportConfig.{name} must be an int >= 1, got {value!r}")
        if self.planner not in PLANNERS:
            raise ValueError(f"TransportConfig.planner must be one of {PLANNERS}, got {self.planner!r}")
        if self.handoff not in HANDOFFS:
            raise ValueError(f"TransportConfig.handoff must be one of {HANDOFFS}, got {self.handoff!r}")
        if self.place_height not in PLACE_HEIGHTS:
            raise ValueError(f"TransportConfig.place_height must be one of {PLACE_HEIGHTS}, got {self.place_height!r}")
        if self.retry_z_g is not None and not (isinstance(self.retry_z_g, (int, float))
                                               and math.isfinite(self.retry_z_g) and self.retry_z_g > 0):
            raise ValueError(f"TransportConfig.retry_z_g must be None or a finite height > 0, m; "
                             f"got {self.retry_z_g!r}")
        if self.grasp_check not in GRASP_CHECKS:
            raise ValueError(f"TransportConfig.grasp_check must be one of {GRASP_CHECKS}, got {self.grasp_check!r}")
        if not (isinstance(self.recovery, int) and self.recovery >= 0):
            raise ValueError(f"TransportConfig.recovery must be an int >= 0, got {self.recovery!r}")

    @property
    def reads_geometry(self) -> bool:
        """Whether the switching policy reads the scene's boxes (obs[OBSTACLES], [OBJECT_BOUNDS],
        [BASKET_BOUNDS]): the clearance planner, the clearance handoff or the release height from
        the boxes (``release_estimated`` reads centers only)."""
        return self.planner != "straight" or self.handoff != "fixed" or self.place_height == "release"

    def delta_o(self) -> np.ndarray:
        """Grasp handoff offset delta_o = (rho_o, z_g), (3,) m."""
        return np.array([*self.rho_o, self.z_g], dtype=float)

    def delta_b(self) -> np.ndarray:
        """Place handoff offset delta_b = (rho_b, z_p), (3,) m."""
        return np.array([*self.rho_b, self.z_p], dtype=float)


def _vec3(name: str, value) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.shape != (3,) or not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be a finite (3,) position in m, got {value!r}")
    return arr


def handoff_position(c_hat, delta) -> np.ndarray:
    """Eq. 7: p^h_j = c_hat_j + delta_j. c_hat (3,) m, delta (3,) m -> (3,) m."""
    return _vec3("c_hat", c_hat) + _vec3("delta", delta)


def controller_action(p_h, p_ee, K_p: float, S: float, gripper_open: bool) -> np.ndarray:
    """kappa_j of Eq. 10: the clipped proportional law of Eq. 8 plus a fixed gripper command.

    a^xyz = clip(S^-1 K_p (p_h - p_ee), -1, 1) per axis; rotation deltas are zero; the gripper is
    g_bar_o = 1 (open, LIBERO -1) during approach and g_bar_b = 0 (closed, LIBERO +1) during
    transport. p_h, p_ee (3,) m; K_p dimensionless; S m -> (7,) action.
    """
    action = np.zeros(ACTION_DIM)
    action[:3] = np.clip(K_p / S * (_vec3("p_h", p_h) - _vec3("p_ee", p_ee)), -1.0, 1.0)  # Eq. 8
    action[6] = paper_to_libero(1.0 if gripper_open else 0.0)  # Eq. 10: g_bar_o = 1, g_bar_b = 0
    return action


def in_handoff_set(p_ee, p_h, epsilon: float) -> bool:
    """Eq. 9: p_ee in H_j = {p : ||p - p^h_j||_2 <= epsilon_j} (boundary included). Positions (3,) m."""
    return bool(np.linalg.norm(_vec3("p_ee", p_ee) - _vec3("p_h", p_h)) <= epsilon)


def coverage_bound(epsilon: float, eta: float, delta) -> float:
    """Eq. 12 right side: epsilon_j + eta_j + ||delta_j||_2, m.

    The largest distance from the true center c_j at which an H_j-triggered handoff can occur when
    the center estimate is within eta_j of c_j. epsilon, eta m; delta (3,) m.
    """
    return float(epsilon + eta + np.linalg.norm(_vec3("delta", delta)))


def covers(epsilon: float, eta: float, delta, r: float) -> bool:
    """True iff every H_j-triggered handoff lies inside the extraction region of radius r (Eq. 12)."""
    return coverage_bound(epsilon, eta, delta) <= r
