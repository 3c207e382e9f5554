"""The verification harness: simulate the paper's closed loop and check its claims.

Data flows one way: scenario -> :func:`simulate` -> :class:`Trace` -> properties -> report.
"""

from verification.simulation import (
    REFERENCE_METHODS,
    Outcome,
    Status,
    Trace,
    position_deviation,
    simulate,
)

__all__ = ["REFERENCE_METHODS", "Outcome", "Status", "Trace", "position_deviation", "simulate"]
