"""One evaluation episode of GloVLA or FullVLA, returning the episode record (see the README, "Conventions").

Both methods run through the same loop, the same simulator, action space, step limit and success
predicate; they differ only in the controller that picks each action:

- ``glovla``: :class:`~glovla.control.HybridPolicy` (transport controller + local grasp / place policies);
- ``fullvla``: :class:`~glovla.control.fullvla.FullVLAController` (one policy, original instruction).

Pixels are rendered only on steps where a learned policy is queried (or on every step when a video
is recorded), so controller steps cost physics only.
"""

from __future__ import annotations

import dataclasses
import time
import traceback
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np

from glovla import constants as K
from glovla.constants import METHODS
from glovla.control.base import Controller, ControllerLog
from glovla.control.fullvla import FullVLAController
from glovla.control.sequence import SequencedHybrid
from glovla.control.switching import HybridPolicy
from glovla.control.transport import TransportConfig
from glovla.evaluation.records import EpisodeRecord
from glovla.geometry import basket_slots
from glovla.grounding import DEFAULT_IDENTIFIER, Target, get_identifier
from glovla.localization import make_localizer
from glovla.localization.base import DEFAULT_LOCALIZER, apply_estimate
from glovla.policies.base import Policy
from glovla.policies.wrappers import TimedPolicy
from glovla.scenes import episode_suite
from glovla.sim import LiberoSim, get_task


@dataclass(frozen=True)
class EpisodeConfig:
    """Settings of one episode.

    Attributes:
        method: ``"glovla"`` or ``"fullvla"``.
        transport: offsets, tolerance, gains, budgets and n_act (n_act is used by both methods).
        max_steps: step limit after warm-up; ``None`` = the suite's (280 for LIBERO-Object).
        record_video: render the agentview on every step and return the frames.
        target: GloVLA's target identifier (:data:`glovla.grounding.IDENTIFIERS`): which object
            the instruction asks for, and so its grasp instruction ell_g.
        localizer: GloVLA's localizer spec (:mod:`glovla.localization`): where the controller
            thinks the target and the basket are (c_hat); FullVLA reads no centers.
    """

    method: str = K.GLOVLA
    transport: TransportConfig = TransportConfig()
    max_steps: int | None = None
    record_video: bool = False
    target: str = DEFAULT_IDENTIFIER
    localizer: str = DEFAULT_LOCALIZER

    def __post_init__(self):
        if self.method not in METHODS:
            raise ValueError(f"method must be one of {METHODS}, got {self.method!r}")
        get_identifier(self.target)  # an unknown name lists the valid ones
        make_localizer(self.localizer)  # a bad spec names the valid forms


def _hybrid(task, policies: dict[str, Policy], transport: TransportConfig, instruction: str,
            target: Target | None = None) -> Controller:
    if task.multi:  # one stage per target, each placing at its own point in the basket
        slots = basket_slots(len(task.targets), K.BASKET_SLOT_SPACING_M)
        stages = [HybridPolicy(policies["grasp"], policies["place"],
                               dataclasses.replace(transport, rho_b=tuple(np.add(transport.rho_b, slot).tolist())),
                               task.grasp_instruction_for(o), task.place_instruction)
                  for o, slot in zip(task.targets, slots)]
        return SequencedHybrid(stages, task.targets)
    grasp = (target or Target(task.object_name, DEFAULT_IDENTIFIER)).grasp_instruction
    return HybridPolicy(policies["grasp"], policies["place"], transport, grasp, task.place_instruction)


def _full(task, policies: dict[str, Policy], transport: TransportConfig, instruction: str,
          target: Target | None = None) -> Controller:
    return FullVLAController(policies["full"], instruction, n_act=transport.n_act)


#: Method -> (the policies it needs, its controller's builder, whether it identifies a target).
#: A new method is one entry here.
CONTROLLERS: dict[str, tuple[tuple[str, ...], Callable[..., Controller], bool]] = {
    K.GLOVLA: (("grasp", "place"), _hybrid, True),
    K.FULLVLA: (("full",), _full, False),
}


def build_controller(method: str, task, policies: dict[str, Policy], transport: TransportConfig,
                     instruction: str | None = None, target: Target | None = None) -> Controller:
    """The stepping controller for ``method``; ``policies`` holds ``grasp`` and ``place`` (glovla)
    or ``full`` (fullvla). ``instruction``: the episode's (default: the task's); ``target``:
    GloVLA's identified target (default: the task's object)."""
    task = get_task(task)
    check_policies(method, policies)
    return CONTROLLERS[method][1](task, policies, transport, instruction or task.instruction, target)


def check_policies(method: str, policies: dict[str, Policy]) -> None:
    """``ValueError`` for an unknown method or a missing policy (before anything is built)."""
    if method not in CONTROLLERS:
        raise ValueError(f"unknown method {method!r}; valid: {sorted(CONTROLLERS)}")
    need = CONTROLLERS[method][0]
    missing = [k for k in need if k not in policies]
    if missing:
        raise ValueError(f"method {method!r} needs policies {list(need)}; missing {missing}")


class ContactCounter:
    """The collision metric of a record (``contacts``): control steps in which the robot or a
    target (every target of a multi-object task) touches another object (the basket and the
    floor do not count) in a way it did not at the episode's start (objects that start in
    contact stay out of it), the objects touched, and the steps per controller mode
    (``app``/``grasp``/``trans``/``place``; FullVLA: ``full``)."""

    def __init__(self, sim: LiberoSim, targets: str | tuple[str, ...], basket_name: str):
        targets = (targets,) if isinstance(targets, str) else tuple(targets)
        self._sim = sim
        self._names = {sim.body_id(n): n for n in sim.body_boxes() if n not in (*targets, basket_name)}
        self._obstacles = np.array(sorted(self._names), dtype=np.int64)
        self._movers = np.array([sim.robot_root(), *(sim.body_id(t) for t in targets)], dtype=np.int64)
        self._start = self._pairs()
        self.steps = 0
        self.by_mode: dict[str, int] = {}
        self.objects: set[str] = set()

    def _pairs(self) -> set[tuple[int, int]]:
        r = self._sim.contact_roots()
        ab = np.isin(r[:, 0], self._movers) & np.isin(r[:, 1], self._obstacles)
        ba = np.isin(r[:, 1], self._movers) & np.isin(r[:, 0], self._obstacles)
        pairs = np.concatenate([r[ab], r[ba][:, ::-1]])
        return {(int(a), int(b)) for a, b in pairs}

    def update(self, mode: str | None = None) -> None:
        """After a control step taken in ``mode``."""
        new = self._pairs() - self._start
        if new:
            self.steps += 1
            if mode is not None:
                self.by_mode[mode] = self.by_mode.get(mode, 0) + 1
            self.objects |= {self._names[b] for _, b in new}

    def to_dict(self) -> dict:
        return {"steps": int(self.steps), "objects": sorted(self.objects), "steps_by_mode": dict(self.by_mode)}


GEOMETRY_KEYS = (K.OBSTACLES, K.OBJECT_BOUNDS, K.BASKET_BOUNDS)


def geometry(sim: LiberoSim, target_name: str, basket_name: str) -> dict:
    """The collision boxes the clearance planner and handoffs read, now (:data:`K.OBSTACLES`
    (N, 2, 3), :data:`K.OBJECT_BOUNDS` and :data:`K.BASKET_BOUNDS` (2, 3): lower and upper
    corners, m; privileged geometry, as a robot's depth map would give it)."""
    data = sim.raw_env.env.sim.data
    boxes = sim.body_boxes()
    return {K.OBSTACLES: np.array([np.stack(b.bounds(data)) for n, b in boxes.items()
                                   if n not in (target_name, basket_name)]).reshape(-1, 2, 3),
            K.OBJECT_BOUNDS: np.stack(boxes[target_name].bounds(data)),
            K.BASKET_BOUNDS: np.stack(boxes[basket_name].bounds(data))}


class WithGeometry(Mapping):
    """An observation plus :func:`geometry`'s boxes, computed on the first read of one of them.

    The switching policy reads the boxes only on a mode entry or a replan, yet they cost 0.5-0.8 ms
    per step to compute (4-7 % of a physics step,
    ``docs/results/rendering/lean_control/geometry_cost.py``); computed lazily, a step that does not
    read them does not pay. A read after the simulator has stepped would see a later state than
    the observation's, so it is refused (``RuntimeError``); everything else reads as the dict.
    """

    def __init__(self, obs: Mapping, sim: LiberoSim, target_name: str, basket_name: str):
        self._obs, self._sim, self._names = obs, sim, (target_name, basket_name)
        self._t = sim.t
        self._geometry: dict | None = None

    def _boxes(self) -> dict:
        if self._geometry is None:
            if self._sim.t != self._t:
                raise RuntimeError(f"the scene's boxes of the observation at step {self._t} were read at step "
                                   f"{self._sim.t}, after the simulator stepped")
            self._geometry = geometry(self._sim, *self._names)
        return self._geometry

    def __getitem__(self, key):
        return self._boxes()[key] if key in GEOMETRY_KEYS else self._obs[key]

    def __contains__(self, key) -> bool:
        return key in GEOMETRY_KEYS or key in self._obs

    def __iter__(self):
        yield from (k for k in self._obs if k not in GEOMETRY_KEYS)
        yield from GEOMETRY_KEYS

    def __len__(self) -> int:
        return len([k for k in self._obs if k not in GEOMETRY_KEYS]) + len(GEOMETRY_KEYS)


def with_geometry(obs: Mapping, sim: LiberoSim, target_name: str, basket_name: str) -> WithGeometry:
    """``obs`` plus the collision boxes the clearance planner and handoffs read (see
    :class:`WithGeometry`: computed when first read, in the step of the observation)."""
    return WithGeometry(obs, sim, target_name, basket_name)


def run_episode(sim: LiberoSim, task, init_index: int, policies: dict[str, Policy],
                config: EpisodeConfig | None = None, seed: int = 0, policy_id: str = "",
                scene: str | None = None) -> dict:
    """Run one episode; returns its record (and ``video`` frames, (T, S, S, 3) uint8, if recorded).

    A policy or simulator failure is caught and recorded in ``error`` (with ``success = False``
    and the traceback in ``traceback``), so that callers can report it apart from a plain failure.
    """
    config = config or EpisodeConfig()
    task = get_task(task)
    timed = {k: TimedPolicy(p) for k, p in policies.items()}
    max_steps = config.max_steps or task.suite_spec.max_steps
    record = EpisodeRecord(suite=episode_suite(task, scene), scene=scene,
                           task=task.short_name, init_index=int(init_index), seed=int(seed),
                           method=config.method, policy_id=policy_id)
    frames = []
    t0 = time.perf_counter()
    renders0 = sim.renders
    video_renders = 0
    np.random.seed(seed % (2**32))  # for policies that sample with numpy's global generator
    ctrl = None
    try:
        check_policies(config.method, timed)  # before the simulator is touched
        obs = sim.reset(task, init_index, scene=scene)
        record.instruction = instruction = obs[K.PROMPT]
        target = None
        if CONTROLLERS[config.method][2]:
            target = get_identifier(config.target).identify(instruction, task, sim.body_boxes())
            record.target = target.to_dict()
        success = sim.success()
        if target is not None and target.object_name != task.object_name:
            # None identified, or another object: GloVLA would carry that one (or nothing) to the
            # basket, which LIBERO's predicate (the task's object in the basket) never counts. The
            # episode ends here as a failure of target identification, without running it.
            max_steps = 0
        ctrl = build_controller(config.method, task, timed, config.transport, instruction,
                                target if target is None or target.object_name is not None else None)
        # the localizer (GloVLA only; the privileged one is the observation itself)
        loc = make_localizer(config.localizer) if CONTROLLERS[config.method][2] else None
        if loc is not None and loc.spec == DEFAULT_LOCALIZER:
            loc = None
        if loc is not None and task.multi:
            raise ValueError(f"localizer {loc.spec!r}: multi-object tasks take the privileged localizer "
                             f"only (a localizer estimates one target per episode)")
        est, est_t = None, -1
        if loc is not None:
            record.localizer = loc.spec
            loc.reset(sim, seed)

        def localized(o):  # a new estimate every ``period`` steps (once per step at most)
            nonlocal est, est_t
            if loc is None:
                return o
            if est is None or (sim.t != est_t and sim.t % loc.period == 0):
                est, est_t = loc.localize(o, sim), sim.t
            return apply_estimate(o, est)

        reads_boxes = config.method == K.GLOVLA and config.transport.reads_geometry
        carried = target.object_name if target is not None and target.object_name else task.object_name

        def observed(o):  # the localizer's centers; the boxes when the planner or the handoff reads them
            o = localized(o)
            return with_geometry(o, sim, sim.target if task.multi else carried, task.basket_name) if reads_boxes else o

        contacts = ContactCounter(sim, task.targets, task.basket_name)
        obs = observed(obs)
        ctrl.reset(obs)
        while sim.t < max_steps and not success:
            ctrl.advance(obs, success)
            if ctrl.done:
                break
            if getattr(ctrl, "target", sim.target) != sim.target:  # a multi-object sequence's next target
                sim.set_target(ctrl.target)
                obs = observed(sim.observe())
            if ctrl.needs_pixels():
                obs = observed(sim.observe(pixels=True))
                if config.record_video:
                    frames.append(obs[K.IMAGE])
            elif config.record_video:  # a frame for the video only: not counted as a policy render
                frames.append(sim.render(sim.config.agentview_camera))
                video_renders += 1
            mode = getattr(ctrl, "mode", "full")  # the mode this step acts in
            sim.step(ctrl.act(obs))
            contacts.update(str(getattr(mode, "value", mode)))
            obs = observed(sim.observe())
            success = sim.success()
        record.contacts = contacts.to_dict()
        record.success = bool(success)
    except Exception as exc:  # recorded, never silently counted as a plain failure
        record.error = f"{type(exc).__name__}: {exc}"
        record.traceback = traceback.format_exc(limit=8)
    record.steps = int(sim.t) if sim.built else 0
    if ctrl is not None and hasattr(ctrl, "steps_per_mode"):  # not if the episode failed before reset
        for name, value in ControllerLog.of(ctrl).record_fields().items():
            setattr(record, name, value)
    record.policy_queries = int(sum(p.queries for p in timed.values()))
    record.policy_time_s = round(sum(p.seconds for p in timed.values()), 6)
    record.renders = int(sim.renders - renders0 - video_renders)  # those the policies needed
    record.wall_s = round(time.perf_counter() - t0, 4)
    out = record.to_dict()
    if config.record_video:
        out["video"] = np.asarray(frames)  # frames, (T, S, S, 3) uint8; the caller writes the GIF
    return out
