"""Transport controller (paper Sec. III-C, Eqs. 7-9), hybrid switching policy (Sec. III-D, Eqs. 10-11)
and its sequence over the targets of a multi-object task."""

from glovla.control.sequence import SequencedHybrid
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
    "SequencedHybrid",
    "TransportConfig",
    "controller_action",
    "coverage_bound",
    "covers",
    "handoff_position",
    "in_handoff_set",
]
