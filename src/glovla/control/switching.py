"""The hybrid switching policy of Sec. III-D (Eqs. 10-11) as a pure state machine.

Four modes alternate between the transport controller and the two local policies (Eq. 10),

    app (kappa_o) -> grasp (pi_g) -> trans (kappa_b) -> place (pi_p) -> end,

switched by deterministic guards (Eq. 11): app -> grasp when p_ee in H_o; grasp -> trans on lift;
trans -> place when p_ee in H_b; place -> end on the official success predicate; and any mode m
moves on when its budget is spent, B_m = 1[t - t_m >= N_m]. A spent budget never ends the episode
early: control passes to the next mode.

Per control step the runner calls, in this order::

    policy.advance(obs, success)   # apply the guards at time t (may enter a learned mode)
    if policy.done: stop
    if policy.needs_pixels(): obs = <observation with pixels>
    action = policy.act(obs)       # a_t; then t += 1

``obs`` is the observation dict of :mod:`glovla.constants`; pixels are needed only when a learned
policy is about to be queried, which :meth:`HybridPolicy.needs_pixels` tells after ``advance``.

Local recovery (beyond the paper; ``TransportConfig.recovery`` = K > 0, off by default): a local
phase's outcome is checked from the observation, and up to K times per episode a failure sends
control back to the transport controller instead of on:

| check | when | back to |
| --- | --- | --- |
| grasp: no lift | grasp's budget spent without the lift guard | app (re-approach the handoff point, c_hat re-read) |
| grasp: closed on nothing | ``grasp_check = "closed"``: fingers closed on nothing, no lift (below) | app |
| transport: object dropped | in trans, the object below rest + lift_margin / 2 | app |
| place: no success, object in hand | place's budget spent, the object still lifted | trans |
| place: no success, object dropped | place's budget spent, the object down | app |

With ``grasp_check = "closed"`` a grasp has also failed once the fingers, open at some step of it,
read within ``EMPTY_GRASP_APERTURE_M`` of closed for ``EMPTY_GRASP_STEPS`` steps in a row.
A re-approach (any retry into app) aims at the grasp handoff with height ``retry_z_g`` when it is
set (z_g otherwise).

Each retry is logged in ``retries`` (``t``, ``mode``, ``check``, ``to``); a retry into app
re-measures the object's resting height. The episode's step limit still bounds everything: the
traced grasps that closed on nothing did so 32-52 steps into their 100-step budget, so the earlier
check leaves a retry the steps that waiting for the budget would spend.

Collision-aware transport (beyond the paper; ``TransportConfig.planner = "clearance"``): in app and
trans the law of Eq. 8 aims at the waypoints of :func:`glovla.control.planning.clearance_path`
(planned on mode entry from ``obs[OBSTACLES]``, again when the handoff point moves by more than
1 cm) instead of at p_h directly; the guards are unchanged. Each plan is logged in ``paths``
(``t``, ``mode``, ``waypoints``).

Clearance-aware grasp handoff (beyond the paper; ``TransportConfig.handoff = "clearance"``): on each
entry into app, rho_o gains the lateral shift of :func:`glovla.control.handoff.clearance_shift`
(from ``obs[OBSTACLES]``, ``obs[OBJECT_BOUNDS]`` and the gripper's heading), which keeps the open
fingertips off the target's neighbours; the grasp handoff's record carries it as ``shift`` (m).
Release place height (beyond the paper; ``TransportConfig.place_height = "release"``): on each
entry into trans, z_p becomes :func:`glovla.control.handoff.release_height` of the object then in
the hand (``obs[OBJECT_BOUNDS]``, ``obs[BASKET_BOUNDS]``); the place handoff's record carries it
as ``z_p`` (m). ``place_height = "release_estimated"`` computes the same height without boxes, from
the estimated centers (the object's now and at rest), the hand's height and
``TransportConfig.support_z`` (:func:`glovla.control.handoff.release_height_estimated`).
"""

from __future__ import annotations

import enum

import numpy as np

from glovla.constants import (
    BASKET_BOUNDS,
    BASKET_CENTER,
    EEF_POS,
    EEF_QUAT,
    EMPTY_GRASP_APERTURE_M,
    EMPTY_GRASP_STEPS,
    GRIPPER_QPOS,
    OBJECT_BOUNDS,
    OBJECT_CENTER,
    OBSTACLES,
    TRUE_BASKET_CENTER,
    TRUE_OBJECT_CENTER,
)
from glovla.control.chunking import ChunkBroker
from glovla.control.handoff import (
    box_corners_xy,
    clearance_shift,
    finger_axis,
    release_height,
    release_height_estimated,
)
from glovla.control.planning import PlannerConfig, clearance_path
from glovla.control.transport import TransportConfig, controller_action, handoff_position, in_handoff_set
from glovla.gripper import observed_open
from glovla.policies.base import Policy


class Mode(str, enum.Enum):
    """Modes m_t of Eq. 10, plus the terminal ``end`` of Eq. 11. Members compare equal to their strings."""

    APP = "app"
    GRASP = "grasp"
    TRANS = "trans"
    PLACE = "place"
    END = "end"


_NEXT = {Mode.APP: Mode.GRASP, Mode.GRASP: Mode.TRANS, Mode.TRANS: Mode.PLACE, Mode.PLACE: Mode.END}
_LEARNED = (Mode.GRASP, Mode.PLACE)


def _vec3(obs: dict, key: str) -> np.ndarray:
    if key not in obs:
        raise KeyError(f"observation lacks {key!r}; it has {sorted(obs)}")
    arr = np.asarray(obs[key], dtype=float)
    if arr.shape != (3,) or not np.all(np.isfinite(arr)):
        raise ValueError(f"observation {key!r} must be a finite (3,) position in m, got {obs[key]!r}")
    return arr


class HybridPolicy:
    """pi_H of Eq. 10 with the guards of Eq. 11; one action per :meth:`act`.

    Args:
        grasp_policy: local grasp policy pi_g (the policy interface: ``infer`` -> (H, 7), ``reset``).
        place_policy: local place policy pi_p.
        config: offsets, tolerance, gains, budgets, lift margin and n_act.
        grasp_instruction: phase instruction l_g sent as the prompt to pi_g
            (the paper's "pick up the <target object>").
        place_instruction: phase instruction l_p sent as the prompt to pi_p ("place it in the basket").

    Per-episode records (reset by :meth:`reset`): ``t`` (steps taken), ``mode``, ``steps_per_mode``
    (steps acted in each of the four modes), ``queries`` (local-policy calls), ``mode_timeline``
    (``(t, mode)`` at each mode entry, starting with ``(0, "app")``) and ``handoffs`` (one dict per
    controller exit: ``mode``, ``t``, ``p_ee`` and ``target`` (m, lists), ``error`` = ||p_ee - target||
    (m), ``center`` (c_hat_j) and ``center_distance`` = ||p_ee - c_hat_j|| (m, Eq. 12's left side),
    and ``guard``, ``"handoff"`` for entry into H_j or ``"budget"``) and ``exits`` (one dict per mode
    exit: ``t``, ``mode`` and the ``guard`` of Eq. 11 that fired: ``"handoff"``, ``"lift"``,
    ``"success"`` or ``"budget"``; with recovery also ``"dropped"`` and ``"closed"``).
    """

    def __init__(
        self,
        grasp_policy: Policy,
        place_policy: Policy,
        config: TransportConfig,
        grasp_instruction: str,
        place_instruction: str,
    ):
        for name, p in (("grasp_policy", grasp_policy), ("place_policy", place_policy)):
            if not isinstance(p, Policy):
                raise TypeError(f"{name} must implement infer(obs) and reset(), got {type(p).__name__}")
        for name, s in (("grasp_instruction", grasp_instruction), ("place_instruction", place_instruction)):
            if not (isinstance(s, str) and s.strip()):
                raise ValueError(f"{name} must be a non-empty string, got {s!r}")
        self.config = config
        self._brokers = {m: ChunkBroker(p, config.n_act, who=f"{m.value} policy")
                         for m, p in ((Mode.GRASP, grasp_policy), (Mode.PLACE, place_policy))}
        self._instructions = {Mode.GRASP: grasp_instruction, Mode.PLACE: place_instruction}
        self._budgets = {Mode.APP: config.N_app, Mode.GRASP: config.N_grasp,
                         Mode.TRANS: config.N_trans, Mode.PLACE: config.N_place}
        self.mode: Mode | None = None  # None until reset
        self._planner = PlannerConfig() if config.planner == "clearance" else None

    # ---------------------------------------------------------------------------------------
    def reset(self, obs: dict, t0: int = 0) -> None:
        """Start an episode in ``app`` at t = ``t0`` (0; a later stage of a multi-object sequence
        starts where the one before ended); record the object's resting height (m) from ``obs``."""
        self.rest_z = float(_vec3(obs, OBJECT_CENTER)[2])
        self.t = int(t0)
        self.mode = Mode.APP
        self.t_mode = self.t  # t_m, the entry time of the current mode
        for b in self._brokers.values():
            b.reset()
        self.steps_per_mode = {m.value: 0 for m in _NEXT}
        self.queries = 0
        self.mode_timeline: list[tuple[int, str]] = [(self.t, Mode.APP.value)]
        self.handoffs: list[dict] = []
        self.exits: list[dict] = []
        self.retries: list[dict] = []
        self.paths: list[dict] = []
        self._path: list[np.ndarray] | None = None
        self._wp = 0
        self._shift: np.ndarray | None = None  # the clearance handoff's shift, chosen on app entry
        self._z_p: float | None = None  # the release place height, chosen on trans entry
        self._empty_since: int | None = None  # first t of the current run of closed-on-nothing readings
        self._opened = False  # the fingers have read open in the current grasp

    @property
    def done(self) -> bool:
        """True once the episode reached ``end``."""
        return self.mode is Mode.END

    def needs_pixels(self) -> bool:
        """True iff the next :meth:`act` queries a local policy (learned mode, empty action queue)
        that reads the camera images.

        Call it after :meth:`advance`, which may have just entered a learned mode.
        """
        return self.mode in _LEARNED and self._brokers[self.mode].needs_pixels

    def _target(self, obs: dict) -> np.ndarray:
        """The current controller target p^h_j (Eq. 7) for app (j = o) or trans (j = b), (3,) m."""
        if self.mode is Mode.APP:
            delta_o = self.config.delta_o()
            if self.config.retry_z_g is not None and any(r["to"] == Mode.APP.value for r in self.retries):
                delta_o[2] = self.config.retry_z_g  # a re-approach: the object is to be grasped again
            return handoff_position(_vec3(obs, OBJECT_CENTER), delta_o + self._grasp_shift(obs))
        delta_b = self.config.delta_b()
        delta_b[2] = self._place_z(obs)
        return handoff_position(_vec3(obs, BASKET_CENTER), delta_b)

    def _place_z(self, obs: dict) -> float:
        """z_p, or the release height of the object in hand (m above the basket center), chosen
        once per transport."""
        if self.config.place_height == "fixed":
            return self.config.z_p
        if self._z_p is not None:
            return self._z_p
        basket_z, ee_z = float(_vec3(obs, BASKET_CENTER)[2]), float(_vec3(obs, EEF_POS)[2])
        if self.config.place_height == "release_estimated":
            self._z_p = release_height_estimated(self.config.z_p, basket_z, ee_z, float(_vec3(obs, OBJECT_CENTER)[2]),
                                                 self.rest_z, self.config.support_z)
            return self._z_p
        for key in (OBJECT_BOUNDS, BASKET_BOUNDS):
            if key not in obs:
                raise KeyError(f"place_height 'release' needs obs[{key!r}] (the episode runner adds it)")
        rim = float(np.asarray(obs[BASKET_BOUNDS], float)[1][2])
        bottom = float(np.asarray(obs[OBJECT_BOUNDS], float)[0][2])
        self._z_p = release_height(self.config.z_p, basket_z, rim, ee_z, bottom)
        return self._z_p

    def _grasp_shift(self, obs: dict) -> np.ndarray:
        """The clearance handoff's lateral shift of rho_o, (3,) m (zero with the fixed handoff)."""
        if self.config.handoff == "fixed":
            return np.zeros(3)
        if self._shift is None:
            for key in (OBSTACLES, OBJECT_BOUNDS, EEF_QUAT):
                if key not in obs:
                    raise KeyError(f"handoff 'clearance' needs obs[{key!r}] (the episode runner adds it)")
            boxes = [(b[0], b[1]) for b in np.asarray(obs[OBSTACLES], float)]
            lo, hi = np.asarray(obs[OBJECT_BOUNDS], float)
            shift = clearance_shift(_vec3(obs, OBJECT_CENTER)[:2], finger_axis(obs[EEF_QUAT]),
                                    box_corners_xy(lo, hi), boxes)
            self._shift = np.array([shift[0], shift[1], 0.0])
        return self._shift

    def _aim(self, obs: dict) -> np.ndarray:
        """What the law of Eq. 8 drives toward now: p_h, or the planner's current waypoint, (3,) m."""
        goal = self._target(obs)
        if self._planner is None:
            return goal
        p_ee = _vec3(obs, EEF_POS)
        if self._path is None or np.linalg.norm(self._path[-1] - goal) > 0.01:
            self._path, self._wp = self._plan(obs, p_ee, goal), 0
            self.paths.append({"t": self.t, "mode": self.mode.value,
                               "waypoints": [np.round(w, 5).tolist() for w in self._path]})
        tol = self._planner.waypoint_tol
        while self._wp < len(self._path) - 1 and np.linalg.norm(p_ee - self._path[self._wp]) <= tol:
            self._wp += 1
        return self._path[self._wp]

    def _plan(self, obs: dict, p_ee: np.ndarray, goal: np.ndarray) -> list[np.ndarray]:
        if OBSTACLES not in obs:
            raise KeyError(f"planner 'clearance' needs obs[{OBSTACLES!r}] (the episode runner adds it)")
        boxes = [(np.asarray(b[0], float), np.asarray(b[1], float)) for b in np.asarray(obs[OBSTACLES], float)]
        below = radius = None
        if self.mode is Mode.TRANS and OBJECT_BOUNDS in obs:  # the carried object hangs under the hand
            lo, hi = np.asarray(obs[OBJECT_BOUNDS], float)
            below = max(self._planner.below, float(p_ee[2] - lo[2]))
            radius = max(self._planner.radius, 0.5 * float(np.linalg.norm(hi[:2] - lo[:2])))
        return clearance_path(p_ee, goal, boxes, self._planner, below=below, radius=radius)

    def _guard(self, obs: dict, success: bool) -> str | None:
        """Which guard of Eq. 11 fires for the current mode at time t, or None."""
        if self.mode in (Mode.APP, Mode.TRANS):
            if in_handoff_set(_vec3(obs, EEF_POS), self._target(obs), self.config.epsilon):
                return "handoff"
        elif self.mode is Mode.GRASP:
            if self._lifted(obs):
                return "lift"
            if self._closed_empty(obs):
                return "closed"
        elif success:
            return "success"
        if self.mode is Mode.TRANS and self._can_retry() and self._dropped(obs):
            return "dropped"
        if self.t - self.t_mode >= self._budgets[self.mode]:  # B_m = 1[t - t_m >= N_m]
            return "budget"
        return None

    def _lifted(self, obs: dict) -> bool:
        return bool(_vec3(obs, OBJECT_CENTER)[2] >= self.rest_z + self.config.lift_margin)

    def _dropped(self, obs: dict) -> bool:
        return bool(_vec3(obs, OBJECT_CENTER)[2] < self.rest_z + 0.5 * self.config.lift_margin)

    def _closed_empty(self, obs: dict) -> bool:
        """``grasp_check = "closed"`` with a retry left: the fingers, open at some step of this
        grasp (Sec. III-B's observed-open test; a retry can enter grasp before they have opened
        again), have since read closed on nothing (max_k |G_t,k| < EMPTY_GRASP_APERTURE_M) for
        EMPTY_GRASP_STEPS steps in a row."""
        if self.config.grasp_check != "closed" or not self._can_retry():
            return False
        if GRIPPER_QPOS not in obs:
            raise KeyError(f"grasp_check 'closed' needs obs[{GRIPPER_QPOS!r}], the two finger positions (m)")
        fingers = np.asarray(obs[GRIPPER_QPOS], dtype=float)
        if fingers.shape != (2,) or not np.all(np.isfinite(fingers)):
            raise ValueError(f"observation {GRIPPER_QPOS!r} must be two finite finger positions in m, got {fingers!r}")
        aperture = float(np.max(np.abs(fingers)))
        if observed_open(fingers):
            self._opened = True  # the fingers opened in this grasp: a closing from now on is pi_g's
        if not self._opened or aperture >= EMPTY_GRASP_APERTURE_M:
            self._empty_since = None
            return False
        if self._empty_since is None:
            self._empty_since = self.t
        return self.t - self._empty_since >= EMPTY_GRASP_STEPS

    def _can_retry(self) -> bool:
        return len(self.retries) < self.config.recovery

    def _retry_to(self, obs: dict, guard: str) -> tuple[Mode, str] | None:
        """Where a failed local phase goes back to, and the check that failed (None: no retry)."""
        if not self._can_retry():
            return None
        if self.mode is Mode.GRASP and guard == "budget":
            return Mode.APP, "grasp: no lift"
        if self.mode is Mode.GRASP and guard == "closed":
            return Mode.APP, "grasp: closed on nothing"
        if self.mode is Mode.TRANS and guard == "dropped":
            return Mode.APP, "transport: object dropped"
        if self.mode is Mode.PLACE and guard == "budget":
            if self._lifted(obs):
                return Mode.TRANS, "place: no success, object in hand"
            return Mode.APP, "place: no success, object dropped"
        return None

    def advance(self, obs: dict, success: bool = False) -> Mode:
        """Apply the guards of Eq. 11 at time t; returns the (possibly new) mode.

        Guards are applied until none fires, so one step may pass through several modes (e.g. a
        handoff into place when the task already succeeded). ``success`` is the official predicate.
        """
        self._require_reset()
        while self.mode is not Mode.END:
            guard = self._guard(obs, success)
            if guard is None:
                break
            if self.mode in (Mode.APP, Mode.TRANS):
                p_ee, target = _vec3(obs, EEF_POS), self._target(obs)
                center = _vec3(obs, OBJECT_CENTER if self.mode is Mode.APP else BASKET_CENTER)
                handoff = {
                    "mode": self.mode.value, "t": self.t, "p_ee": p_ee.tolist(), "target": target.tolist(),
                    "error": float(np.linalg.norm(p_ee - target)), "guard": guard,
                    # ||p_ee - c_hat_j||: the left side of Eq. 12 (c_hat = c in simulation)
                    "center": center.tolist(), "center_distance": float(np.linalg.norm(p_ee - center)),
                }
                if self.mode is Mode.APP and self._shift is not None:
                    handoff["shift"] = self._shift[:2].tolist()
                if self.mode is Mode.TRANS and self._z_p is not None:
                    handoff["z_p"] = self._z_p
                true_key = TRUE_OBJECT_CENTER if self.mode is Mode.APP else TRUE_BASKET_CENTER
                if true_key in obs:  # a localizer's estimate: keep its error ||c_hat_j - c_j|| (Eq. 12)
                    truth = _vec3(obs, true_key)
                    handoff["true_center"] = truth.tolist()
                    handoff["localization_error"] = float(np.linalg.norm(center - truth))
                self.handoffs.append(handoff)
            self.exits.append({"t": self.t, "mode": self.mode.value, "guard": guard})
            retry = self._retry_to(obs, guard)
            if retry is not None:
                to, check = retry
                self.retries.append({"t": self.t, "mode": self.mode.value, "check": check, "to": to.value})
                if to is Mode.APP:
                    self.rest_z = float(_vec3(obs, OBJECT_CENTER)[2])  # where it lies now
                self.mode = to
            else:
                self.mode = _NEXT[self.mode]
            self.t_mode = self.t
            self._empty_since, self._opened = None, False
            self._path = None  # a controller mode plans its own path on entry
            if self.mode is Mode.APP:
                self._shift = None  # a re-approach chooses its handoff again (the object may have moved)
            if self.mode is Mode.TRANS:
                self._z_p = None  # measured with the object in the hand now
            for b in self._brokers.values():  # a learned mode re-queries its policy on entry
                b.clear()
            self.mode_timeline.append((self.t, self.mode.value))
        return self.mode

    def act(self, obs: dict) -> np.ndarray:
        """The action a_t of Eq. 10 for the current mode, (7,) LIBERO OSC_POSE; then t += 1.

        Controller modes evaluate kappa_j every step; learned modes execute the first n_act actions
        of each chunk before re-querying, with ``obs[PROMPT]`` replaced by the phase instruction.
        """
        self._require_reset()
        if self.mode is Mode.END:
            raise RuntimeError("the episode has ended (mode 'end'); call reset(obs) to start another")
        if self.mode in _LEARNED:
            action, queried = self._brokers[self.mode].next(obs, self._instructions[self.mode])
            self.queries += int(queried)
        else:
            action = controller_action(
                self._aim(obs), _vec3(obs, EEF_POS), self.config.K_p, self.config.S,
                gripper_open=self.mode is Mode.APP,
            )
        self.steps_per_mode[self.mode.value] += 1
        self.t += 1
        return action

    def _require_reset(self) -> None:
        if self.mode is None:
            raise RuntimeError("call reset(obs) before advance() or act()")
