"""Clients that put remote or foreign policies behind our policy interface.

- :class:`~glovla.policies.clients.openpi.OpenPIClientPolicy`: an openpi websocket policy server
  (``glovla[serve]``);
- :class:`~glovla.policies.clients.gr00t.Gr00tClientPolicy`: a GR00T ZeroMQ policy server
  (``glovla[gr00t]``);
- :class:`~glovla.policies.clients.lerobot.LeRobotPolicy`: a LeRobot checkpoint run in-process.

Each class is imported on first use, so importing this package needs none of the extras.
Errors a caller may want to tell apart are defined here: :class:`PolicyConnectionError` (the server
could not be reached or did not answer in time, after retries) and :class:`RemotePolicyError`
(the server answered with an error, e.g. a traceback).
"""

from __future__ import annotations

import importlib

from glovla.errors import UserError

__all__ = ["Gr00tClientPolicy", "LeRobotPolicy", "OpenPIClientPolicy", "PolicyConnectionError",
           "RemotePolicyError", "backoff_delay"]

_LAZY = {"OpenPIClientPolicy": "openpi", "Gr00tClientPolicy": "gr00t", "LeRobotPolicy": "lerobot"}

#: upper bound of one backoff sleep, s
MAX_BACKOFF_S = 10.0


class PolicyConnectionError(UserError, ConnectionError):
    """The policy server could not be reached, or did not reply in time, after all retries."""


class RemotePolicyError(RuntimeError):
    """The policy server replied with an error (its message or traceback is in ``str(exc)``)."""


def backoff_delay(attempt: int, backoff_s: float) -> float:
    """Sleep before retry ``attempt`` (0-based): ``backoff_s * 2**attempt`` capped at 10 s."""
    return min(backoff_s * (2.0 ** attempt), MAX_BACKOFF_S)


def check_retry_args(retries: int, backoff_s: float) -> None:
    """Validate the retry settings shared by the clients."""
    if int(retries) != retries or retries < 0:
        raise ValueError(f"retries must be an integer >= 0, got {retries!r}")
    if not backoff_s >= 0:
        raise ValueError(f"backoff_s must be >= 0 s, got {backoff_s!r}")


def __getattr__(name: str):
    if name in _LAZY:
        module = importlib.import_module(f"{__name__}.{_LAZY[name]}")
        return getattr(module, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
