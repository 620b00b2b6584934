"""A privileged scripted pick-and-place expert for LIBERO-Object.

It reads the target's and the basket's poses and bounding boxes from the simulator (privileged
information no learned policy gets) and acts in the same 7D OSC_POSE action space, through the same
:class:`~glovla.sim.LiberoSim`, as every other policy. It implements the policy interface and
returns one action per query (H = 1).

A demo is a sequence of phases, each a proportional move to a waypoint (or a gripper wait):

    via -> hover -> pregrasp -> descend -> close -> lift -> carry -> lower -> release -> retreat

``start_phase`` lets it start later in that sequence: the oracle local policies of
:mod:`glovla.policies.oracle` start at ``pregrasp`` (grasp) and ``lower`` (place).

Seeded variation (:class:`ExpertConfig` ranges; one ``numpy`` generator per episode) changes the
approach path (a lateral via point), the speed, the hover, grasp and release heights and the
place point inside the basket, so that 50 demos of a task are not 50 copies of one trajectory;
the same seed reproduces a demo exactly.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from glovla import constants as K
from glovla.control.handoff import FINGER_REACH_M, MIN_CLEARANCE_M, SHIFT_COST, shift_candidates
from glovla.geometry import Rotation, basket_slots, rot_z, rotvec_between
from glovla.gripper import LIBERO_CLOSE, LIBERO_OPEN
from glovla.policies.base import BasePolicy

#: Distance from the grip site down to the fingertips of the Panda gripper, m (measured in LIBERO).
FINGERTIP_BELOW_SITE_M = 0.011


@dataclass(frozen=True)
class ExpertConfig:
    """Gains, tolerances and the seeded variation ranges of :class:`ScriptedExpert` (units: m, steps).

    Each ``*_range`` is a closed interval ``(low, high)`` sampled uniformly once per episode.
    """

    kp: float = 1.2  #: vertical proportional gain (dimensionless), a = clip(kp * err / 0.05 m)
    kp_xy: float = 2.0  #: horizontal proportional gain (stiffer: lateral errors matter at grasp)
    descend_speed: float = 0.6  #: cap on |a| for the final descent onto the object
    pregrasp_above_top: float = 0.015  #: fingertips above the object top before the final descent, m
    tol_pregrasp_xy: float = 0.005
    finger_reach_m: float = FINGER_REACH_M  #: half-distance between open fingertips incl. pads, m
    max_grasp_width_m: float = 0.072  #: widest object extent the open gripper closes on, m
    #: fit margin per side, (max_grasp_width_m - extent) / 2, below which a grasp is penalized by
    #: the shortfall, m (why: docs/notes/expert.md)
    min_fit_margin_m: float = 0.005
    min_clearance_m: float = MIN_CLEARANCE_M  #: fingertip clearance to neighbours below which the expert yaws
    k_rot: float = 0.6  #: gain holding the start orientation, a_rot = clip(k_rot * err / 0.5 rad)
    #: a start whose gripper axis is tilted from straight down by more than this (deg) is held
    #: level instead (its heading kept): LIBERO's own starts tilt ~3 deg and are held as they are;
    #: LIBERO-Plus's robot-init starts tilt up to ~33 deg, and a tilted hand misses flat boxes
    level_above_deg: float = 10.0
    speed_range: tuple[float, float] = (0.7, 1.0)  #: cap on |a_xyz| per axis
    via_lateral_range: tuple[float, float] = (-0.06, 0.06)  #: via-point offset across the path, m
    via_height_range: tuple[float, float] = (0.0, 0.05)  #: via point above the start height, m
    hover_above_top_range: tuple[float, float] = (0.06, 0.10)  #: hover height above object top, m
    grasp_height_frac_range: tuple[float, float] = (0.45, 0.65)  #: grasp height / object height
    grasp_min_above_floor: float = 0.014  #: lowest grip-site height above the object bottom, m
    #: deepest grip site below the object's top, m; the hand's collision box is 0.033 m above the
    #: site, so a deeper grip lands the palm on a tall object's top (docs/notes/expert.md)
    max_grasp_depth_m: float = 0.02
    place_offset_range: tuple[float, float] = (-0.02, 0.02)  #: place point xy offset from basket center, m
    release_above_rim_range: tuple[float, float] = (0.02, 0.05)  #: object bottom above basket rim, m
    #: multi-object tasks: distance between neighbouring place points, along world y, m (the N
    #: targets go to N points centred on the basket, :func:`glovla.geometry.basket_slots`)
    slot_spacing_m: float = K.BASKET_SLOT_SPACING_M
    carry_above_rim: float = 0.06  #: object bottom above the basket rim while carrying, m
    lift_height: float = 0.24  #: grip-site height after grasping (before clearance check), m
    tol_via: float = 0.03
    tol_hover_xy: float = 0.008
    tol_hover_z: float = 0.02
    tol_descend: float = 0.008
    tol_carry_xy: float = 0.015
    tol_place: float = 0.015
    #: most steps the closed gripper waits before the lift; with ``close_settle_m`` > 0 the lift
    #: starts earlier, once the fingers have settled
    close_steps: int = 12
    #: the fingers count as settled (closed on the object) when neither finger joint moved more
    #: than this in the last control step, m; then the lift starts at once. 0 disables it: the
    #: expert waits the fixed ``close_steps`` (docs/notes/expert.md)
    close_settle_m: float = 2e-4
    close_min_steps: int = 3  #: steps the gripper closes before settling is tested
    release_steps: int = 12
    phase_budget: int = 60  #: no phase may take more steps than this


def level_gripper(r: np.ndarray, above_deg: float) -> np.ndarray:
    """``r`` (3, 3), turned so that its z axis (the gripper's approach axis) points straight down,
    by the smallest rotation, if it is tilted by more than ``above_deg``; else ``r`` itself."""
    z = r[:, 2]
    down = np.array([0.0, 0.0, -1.0])
    tilt = float(np.arccos(np.clip(z @ down, -1.0, 1.0)))
    if tilt <= np.radians(above_deg):
        return r
    axis = np.cross(z, down)
    return Rotation.from_axis_angle(axis / np.linalg.norm(axis), tilt).matrix() @ r


_PHASES = ("via", "hover", "pregrasp", "descend", "close", "lift", "carry", "lower", "release", "retreat", "done")


class ScriptedExpert(BasePolicy):
    """Privileged pick-and-place expert (one action per query).

    Args:
        sim: the :class:`~glovla.sim.LiberoSim` it acts in (read for object and basket boxes).
        seed: seeds the per-episode variation; ``reset(seed)`` may change it.
        config: :class:`ExpertConfig`.
        reads_pixels: whether the episode runner renders the camera images for each query
            (:class:`~glovla.policies.base.Policy`). The expert never reads them (``False``);
            ``True`` makes it a stand-in that costs a learned policy's frames (a benchmark that
            counts renders).
    """

    def __init__(self, sim, seed: int = 0, config: ExpertConfig | None = None, start_phase: str = "via",
                 reads_pixels: bool = False):
        if start_phase not in _PHASES:
            raise ValueError(f"start_phase must be one of {_PHASES}, got {start_phase!r}")
        self.reads_pixels = bool(reads_pixels)
        self.sim = sim
        self.config = config or ExpertConfig()
        self.seed = int(seed)
        self.start_phase = start_phase
        self.reset()

    # -------------------------------------------------------------- episode state
    def reset(self, seed: int | None = None) -> None:
        if seed is not None:
            self.seed = int(seed)
        c = self.config
        rng = np.random.default_rng(self.seed)
        u = lambda r: float(rng.uniform(*r))  # noqa: E731
        self.params = {
            "speed": u(c.speed_range),
            "via_lateral": u(c.via_lateral_range),
            "via_height": u(c.via_height_range),
            "hover_above_top": u(c.hover_above_top_range),
            "grasp_height_frac": u(c.grasp_height_frac_range),
            "place_dx": u(c.place_offset_range),
            "place_dy": u(c.place_offset_range),
            "release_above_rim": u(c.release_above_rim_range),
        }
        self.phase = self.start_phase
        self.phase_steps = 0
        self._r_hold: np.ndarray | None = None
        self._start: np.ndarray | None = None
        self._grasp_offset: float | None = None  # grip-site height above the object bottom at grasp
        self.grasp_shift = np.zeros(2)  # grasp point minus object center in xy, m
        self._slot: np.ndarray | None = None  # place point minus basket center in xy, m (first use)
        self.yaw_change = 0.0  # gripper yaw change chosen for the grasp, rad
        self._prev_fingers: np.ndarray | None = None  # finger joints at the last query, m
        self.phase_log: list[str] = []

    # -------------------------------------------------------------- geometry
    @property
    def slot(self) -> np.ndarray:
        """The place point minus the basket center in xy (before the random offset), (2,) m: the
        centre for a single-object task; in a multi-object task the simulator's current target's
        point of :func:`glovla.geometry.basket_slots` (read at first use, so that an expert made
        or reset before the simulator moved on to its target still places it at its own point)."""
        if self._slot is None:
            targets = tuple(getattr(getattr(self.sim, "task", None), "targets", ()))
            self._slot = np.zeros(2)
            if len(targets) > 1:
                slots = basket_slots(len(targets), self.config.slot_spacing_m)
                self._slot = slots[targets.index(self.sim.target)]
        return self._slot

    def _targets(self, obs) -> dict[str, np.ndarray]:
        c, p = self.config, self.params
        lo, hi = self.sim.object_bounds()
        blo, bhi = self.sim.basket_bounds()
        obj_c = np.asarray(obs[K.OBJECT_CENTER]).copy()
        if self._grasp_offset is None:  # until the grasp, aim at the chosen grasp point
            obj_c[:2] += self.grasp_shift
        bas_c = np.asarray(obs[K.BASKET_CENTER])
        height = float(hi[2] - lo[2])
        grasp_off = self._grasp_offset
        if grasp_off is None:
            grasp_off = max(p["grasp_height_frac"] * height, height - c.max_grasp_depth_m, c.grasp_min_above_floor)
        hover_z = hi[2] + p["hover_above_top"]
        start = self._start
        # Via point: halfway to the hover point, offset sideways (perpendicular to the path in xy).
        hover = np.array([obj_c[0], obj_c[1], hover_z])
        d = hover[:2] - start[:2]
        n = np.array([-d[1], d[0]]) / (np.linalg.norm(d) + 1e-9)
        via = np.r_[(start[:2] + hover[:2]) / 2.0 + p["via_lateral"] * n, max(start[2], hover_z) + p["via_height"]]
        rim = float(bhi[2])
        carry_z = rim + c.carry_above_rim + grasp_off
        place_xy = bas_c[:2] + self.slot + np.array([p["place_dx"], p["place_dy"]])
        return {
            "via": via,
            "hover": hover,
            "pregrasp": np.array([obj_c[0], obj_c[1], hi[2] + c.pregrasp_above_top + FINGERTIP_BELOW_SITE_M]),
            "descend": np.array([obj_c[0], obj_c[1], lo[2] + grasp_off]),
            "lift": np.array([np.nan, np.nan, max(c.lift_height, carry_z)]),
            "carry": np.r_[place_xy, max(c.lift_height, carry_z)],
            "lower": np.r_[place_xy, rim + p["release_above_rim"] + grasp_off],
            "retreat": np.r_[place_xy, max(c.lift_height, carry_z) + 0.03],
        }

    def _move(self, eef, target, rot_cmd, grip, speed: float | None = None) -> np.ndarray:
        c, p = self.config, self.params
        err = np.where(np.isnan(target), 0.0, target - eef)
        gain = np.array([c.kp_xy, c.kp_xy, c.kp])
        cap = p["speed"] if speed is None else min(speed, p["speed"])
        a_xyz = np.clip(gain * err / K.OSC_POS_SCALE_M, -cap, cap)
        return np.r_[a_xyz, rot_cmd, grip]

    def _choose_yaw(self, obs) -> float:
        """Yaw change (rad, about world z) for the grasp: the fingers must fit across the object
        with margin and clear the neighbouring objects; prefer no rotation, then no shift."""
        c = self.config
        t1, t2 = self.sim.fingertips()
        axis0 = (t2 - t1)[:2] / (np.linalg.norm((t2 - t1)[:2]) + 1e-9)
        corners = self.sim.object_corners()[:, :2]
        center = np.asarray(obs[K.OBJECT_CENTER])[:2]
        others = list(self.sim.other_object_bounds().values())
        best, best_score, best_shift = 0.0, -np.inf, np.zeros(2)
        for dpsi in np.deg2rad([0.0, 45.0, -45.0, 90.0, -90.0, 22.5, -22.5, 67.5, -67.5]):
            axis = rot_z(dpsi)[:2, :2] @ axis0
            proj = corners @ axis
            width = float(proj.max() - proj.min())
            if width > c.max_grasp_width_m:
                continue
            tight = max(c.min_fit_margin_m - (c.max_grasp_width_m - width) / 2.0, 0.0)
            # the grasp-point shifts of glovla.control.handoff (GloVLA's clearance handoff uses them too)
            for shift, vec, clearance in shift_candidates(center, axis, corners, others, c.finger_reach_m):
                score = min(clearance, c.min_clearance_m) - tight - 1e-3 * abs(dpsi) - SHIFT_COST * abs(shift)
                if score > best_score:
                    best, best_score, best_shift = float(dpsi), score, vec
        self.yaw_change = best
        self.grasp_shift = best_shift
        return best

    # -------------------------------------------------------------- policy interface
    def infer(self, obs: dict) -> dict:
        c = self.config
        eef = np.asarray(obs[K.EEF_POS], dtype=float)
        r_cur = Rotation.from_xyzw(obs[K.EEF_QUAT]).matrix()
        if self._r_hold is None:
            self._start = eef.copy()
            grasping_ahead = _PHASES.index(self.phase) <= _PHASES.index("pregrasp")
            r_start = level_gripper(r_cur, c.level_above_deg)
            self._r_hold = (rot_z(self._choose_yaw(obs)) if grasping_ahead else np.eye(3)) @ r_start
        rot = np.clip(c.k_rot * rotvec_between(self._r_hold, r_cur) / K.OSC_ROT_SCALE_RAD, -1.0, 1.0)
        tg = self._targets(obs)
        fingers = np.asarray(obs[K.GRIPPER_QPOS], dtype=float)
        settled = (c.close_settle_m > 0 and self._prev_fingers is not None
                   and float(np.max(np.abs(fingers - self._prev_fingers))) <= c.close_settle_m)
        self._prev_fingers = fingers

        # Guards: advance the phase (possibly several in one step) before acting.
        step = _Step(eef=eef, tg=tg, rot=rot, settled=settled)
        while True:
            step.n = self.phase_steps
            step.over = step.n >= c.phase_budget
            row = _PHASE_TABLE[self.phase]
            if row.ends is None or not row.ends(self, step):
                break
            if row.on_exit is not None:
                row.on_exit(self, step)
            self.phase, self.phase_steps = _NEXT_PHASE[self.phase], 0
            step.tg = self._targets(obs)
        ph = self.phase
        a = _PHASE_TABLE[ph].act(self, step, ph)
        self.phase_steps += 1
        self.phase_log.append(ph)
        return {"actions": np.clip(a, -1.0, 1.0)[None, :]}


# ---------------------------------------------------------------------------------- phase table
@dataclass
class _Step:
    """What one query knows: the end effector (m), the phase targets (m), the rotation command,
    whether the fingers settled, and the current phase's step count and budget flag."""

    eef: np.ndarray
    tg: dict
    rot: np.ndarray
    settled: bool
    n: int = 0
    over: bool = False

    def dist(self, key: str, xy_only: bool = False) -> float:
        """Distance from the end effector to target ``key`` (NaN axes ignored), m."""
        t = self.tg[key]
        e = np.where(np.isnan(t), 0.0, t - self.eef)
        return float(np.linalg.norm(e[:2] if xy_only else e))


@dataclass(frozen=True)
class _Phase:
    """One row of the expert's phase table: when the phase ends (``None``: never), what happens
    as it ends, and the action while in it. ``act(expert, step, phase)``."""

    ends: Callable[[ScriptedExpert, _Step], bool] | None
    act: Callable[[ScriptedExpert, _Step, str], np.ndarray]
    on_exit: Callable[[ScriptedExpert, _Step], None] | None = None


def _at_hover_height(e: ScriptedExpert, s: _Step, key: str, tol_xy: float) -> bool:
    return s.dist(key, True) < tol_xy and abs(s.tg[key][2] - s.eef[2]) < e.config.tol_hover_z


def _remember_grasp_height(e: ScriptedExpert, s: _Step) -> None:
    lo, _ = e.sim.object_bounds()
    e._grasp_offset = float(s.eef[2] - lo[2])  # grip-site height above the object bottom


def _open_move(e, s, ph):
    return e._move(s.eef, s.tg[ph], s.rot, LIBERO_OPEN)


def _closed_move(e, s, ph):
    return e._move(s.eef, s.tg[ph], s.rot, LIBERO_CLOSE)


def _hold(e, s, ph):  # no translation; keep the orientation; gripper open
    return np.r_[0.0, 0.0, 0.0, s.rot, LIBERO_OPEN]


_PHASE_TABLE: dict[str, _Phase] = {
    "via": _Phase(lambda e, s: s.dist("via") < e.config.tol_via or s.over, _open_move),
    "hover": _Phase(lambda e, s: _at_hover_height(e, s, "hover", e.config.tol_hover_xy) or s.over, _open_move),
    "pregrasp": _Phase(lambda e, s: _at_hover_height(e, s, "pregrasp", e.config.tol_pregrasp_xy) or s.over,
                       _open_move),
    "descend": _Phase(lambda e, s: s.dist("descend") < e.config.tol_descend or s.over,
                      lambda e, s, ph: e._move(s.eef, s.tg[ph], s.rot, LIBERO_OPEN, speed=e.config.descend_speed),
                      on_exit=_remember_grasp_height),
    # the close holds position (translation masked) while the fingers close
    "close": _Phase(lambda e, s: s.n >= e.config.close_steps or (s.n >= e.config.close_min_steps and s.settled),
                    lambda e, s, ph: e._move(s.eef, s.tg["descend"], s.rot, LIBERO_CLOSE) * np.r_[0, 0, 0, 1, 1, 1, 1]),
    "lift": _Phase(lambda e, s: abs(s.tg["lift"][2] - s.eef[2]) < 0.02 or s.over, _closed_move),
    "carry": _Phase(lambda e, s: s.dist("carry", True) < e.config.tol_carry_xy or s.over, _closed_move),
    "lower": _Phase(lambda e, s: s.dist("lower") < e.config.tol_place or s.over, _closed_move),
    "release": _Phase(lambda e, s: s.n >= e.config.release_steps, _hold),
    "retreat": _Phase(lambda e, s: s.dist("retreat") < 0.02 or s.over, _open_move),
    "done": _Phase(None, _hold),
}
_NEXT_PHASE = dict(zip(_PHASES[:-1], _PHASES[1:]))  # the phases run in _PHASES order
