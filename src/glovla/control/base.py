"""The controller protocol: what the episode runner drives, step by step.

Both methods are controllers: :class:`~glovla.control.HybridPolicy` (GloVLA: transport
controller and local policies, Eqs. 10-11) and :class:`~glovla.control.fullvla.FullVLAController`
(one policy for the whole episode). Per control step the runner calls, in this order::

    ctrl.advance(obs, success)     # apply the guards at time t
    if ctrl.done: stop
    if ctrl.needs_pixels(): obs = <observation with pixels>
    action = ctrl.act(obs)         # a_t, (7,) LIBERO OSC_POSE

and after the episode reads its log (the fields of the episode record's controller log).
A new controller implements this protocol and registers a builder in
:data:`glovla.evaluation.episode.CONTROLLERS`.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np


@runtime_checkable
class Controller(Protocol):
    """One episode's stepping controller.

    Log attributes (valid after :meth:`reset`): ``queries`` (policy calls), ``steps_per_mode``
    (``{mode: steps}``), ``mode_timeline`` (``[(t, mode)]`` at each mode entry), ``handoffs``
    (one dict per controller exit, GloVLA) and ``exits`` (one dict per mode exit).
    """

    queries: int
    steps_per_mode: dict
    mode_timeline: list
    handoffs: list
    exits: list

    def reset(self, obs: dict) -> None: ...

    @property
    def done(self) -> bool: ...

    def advance(self, obs: dict, success: bool = False): ...

    def needs_pixels(self) -> bool: ...

    def act(self, obs: dict) -> np.ndarray: ...
