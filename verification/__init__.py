"""The verification harness: simulate the paper's closed loop and check its claims.

Data flows one way: scenario -> :func:`simulate` -> :class:`Trace` -> properties -> report.
The public names load on first use, so that the command line starts without the compiled
kernel when a command does not need it.
"""

from __future__ import annotations

import importlib
from typing import Any

__all__ = ["REFERENCE_METHODS", "Outcome", "Status", "Trace", "position_deviation", "simulate"]


def __getattr__(name: str) -> Any:
    if name in __all__:
        return getattr(importlib.import_module("verification.simulation._run"), name)
    raise AttributeError(f"module 'verification' has no attribute {name!r}")
