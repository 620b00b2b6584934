"""The controller protocol: what the episode runner drives, step by step.

Both methods are controllers: :class:`~glovla.control.HybridPolicy` (GloVLA: transport
controller and local policies, Eqs. 10-11) and :class:`~glovla.control.fullvla.FullVLAController`
(one policy for the whole episode). Per control step the runner calls, in this order::

    ctrl.advance(obs, success)     # apply the guards at time t
    if ctrl.done: stop
    if ctrl.needs_pixels(): obs = <observation with pixels>
    action = ctrl.act(obs)         # a_t, (7,) LIBERO OSC_POSE

and after the episode reads its log, :meth:`ControllerLog.of` (the episode record's controller
log; :meth:`ControllerLog.of_record` reads it back from a record).
A new controller implements this protocol and registers a builder in
:data:`glovla.evaluation.episode.CONTROLLERS`.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import NotRequired, Protocol, TypedDict, runtime_checkable

import numpy as np


class ModeExit(TypedDict):
    """One mode exit: at step ``t`` mode ``mode`` left because ``guard`` fired (``"handoff"``:
    the end effector entered H_j; ``"lift"``/``"success"``: the local policy's goal guard;
    ``"budget"``: Eq. 11's step budget B_m)."""

    t: int
    mode: str
    guard: str


class Handoff(TypedDict):
    """One exit of the transport controller (approach or transport), Eqs. 7-9 and 12: the end
    effector ``p_ee``, the handoff point ``target`` = c_hat + delta and the center ``center``
    (m, world frame), ``error`` = ||p_ee - target|| and ``center_distance`` = ||p_ee - c_hat|| (m);
    with a localizer other than the privileged one also ``true_center`` c and
    ``localization_error`` = ||c_hat - c|| (m)."""

    t: int
    mode: str
    guard: str
    p_ee: list
    target: list
    center: list
    error: float
    center_distance: float
    true_center: NotRequired[list]
    localization_error: NotRequired[float]


@dataclass(frozen=True)
class ControllerLog:
    """What a controller did in one episode, as the episode record keeps it.

    Attributes:
        steps_per_mode: ``{mode: control steps acted in it}``.
        mode_timeline: ``(t, mode)`` at each mode entry, starting at t = 0.
        handoffs: one :class:`Handoff` per transport-controller exit (GloVLA; none for FullVLA).
        exits: one :class:`ModeExit` per mode exit, in order.
        retries: one dict per local-recovery retry (``t``, ``mode``, ``check``, ``to``; GloVLA
            with ``recovery`` > 0).
        paths: one dict per planned transport path (``t``, ``mode``, ``waypoints`` in m; GloVLA
            with ``planner`` = ``clearance``).
    """

    steps_per_mode: Mapping[str, int]
    mode_timeline: tuple[tuple[int, str], ...]
    handoffs: tuple[Handoff, ...] = ()
    exits: tuple[ModeExit, ...] = ()
    retries: tuple[dict, ...] = ()
    paths: tuple[dict, ...] = ()

    @classmethod
    def of(cls, ctrl: Controller) -> ControllerLog:
        """A copy of ``ctrl``'s log (valid after its :meth:`~Controller.reset`)."""
        return cls(steps_per_mode=dict(ctrl.steps_per_mode),
                   mode_timeline=tuple((int(t), str(m)) for t, m in ctrl.mode_timeline),
                   handoffs=tuple(dict(h) for h in ctrl.handoffs), exits=tuple(dict(e) for e in ctrl.exits),
                   retries=tuple(dict(r) for r in getattr(ctrl, "retries", ())),
                   paths=tuple(dict(p) for p in getattr(ctrl, "paths", ())))

    @classmethod
    def of_record(cls, record: Mapping) -> ControllerLog:
        """The log an episode record holds (records are JSON: timelines as lists)."""
        return cls(steps_per_mode=dict(record.get("steps_per_mode") or {}),
                   mode_timeline=tuple((int(t), str(m)) for t, m in record.get("mode_timeline") or ()),
                   handoffs=tuple(record.get("handoffs") or ()), exits=tuple(record.get("exits") or ()),
                   retries=tuple(record.get("retries") or ()), paths=tuple(record.get("paths") or ()))

    def record_fields(self) -> dict:
        """The record's controller-log fields, JSON-ready."""
        return {"steps_per_mode": dict(self.steps_per_mode), "mode_timeline": [list(x) for x in self.mode_timeline],
                "handoffs": [dict(h) for h in self.handoffs], "exits": [dict(e) for e in self.exits],
                "retries": [dict(r) for r in self.retries], "paths": [dict(p) for p in self.paths]}

    def first_budget_exit(self) -> ModeExit | None:
        """The first exit by a spent step budget (where a failed episode went wrong), or None. A
        grasp that local recovery's early check found closed on nothing (guard ``closed``) counts
        as its budget spent: it is the same failure, caught sooner."""
        return next((e for e in self.exits if e["guard"] in ("budget", "closed")), None)


@runtime_checkable
class Controller(Protocol):
    """One episode's stepping controller.

    Log attributes (valid after :meth:`reset`; :meth:`ControllerLog.of` copies them): ``queries``
    (policy calls), ``steps_per_mode`` (``{mode: steps}``), ``mode_timeline`` (``[(t, mode)]`` at
    each mode entry), ``handoffs`` (one :class:`Handoff` per controller exit, GloVLA) and
    ``exits`` (one :class:`ModeExit` per mode exit).
    """

    queries: int
    steps_per_mode: dict
    mode_timeline: list
    handoffs: list[Handoff]
    exits: list[ModeExit]

    def reset(self, obs: dict) -> None: ...

    @property
    def done(self) -> bool: ...

    def advance(self, obs: dict, success: bool = False): ...

    def needs_pixels(self) -> bool: ...

    def act(self, obs: dict) -> np.ndarray: ...
