"""Transport controller (paper Sec. III-C, Eqs. 7-9) and hybrid switching policy (Sec. III-D, Eqs. 10-11)."""

from glovla.control.switching import HybridPolicy, Mode
from glovla.control.transport import (
    TransportConfig,
    controller_action,
    coverage_bound,
    covers,
    handoff_position,
    in_handoff_set,
)

__all__ = [
    "HybridPolicy",
    "Mode",
    "TransportConfig",
    "controller_action",
    "coverage_bound",
    "covers",
    "handoff_position",
    "in_handoff_set",
]
