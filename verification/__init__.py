"""The verification harness: simulate the paper's closed loop and check its claims.

Data flows one way: scenario -> :func:`simulate` -> :class:`Trace` -> :func:`check_trace` ->
:func:`run_check` (search, re-check, record) -> :func:`build_registry` (the claims). The public
names load on first use, so that the command line starts without the compiled kernel when a
command does not need it; each subpackage has a facade of its own for the rest.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from verification._lazy import attach

if TYPE_CHECKING:
    from verification.claims import build_registry as build_registry
    from verification.properties import Verdict as Verdict
    from verification.properties import check_trace as check_trace
    from verification.search import CheckSummary as CheckSummary
    from verification.search import run_check as run_check
    from verification.simulation import REFERENCE_METHODS as REFERENCE_METHODS
    from verification.simulation import Outcome as Outcome
    from verification.simulation import Status as Status
    from verification.simulation import Trace as Trace
    from verification.simulation import position_deviation as position_deviation
    from verification.simulation import simulate as simulate

if not TYPE_CHECKING:  # a type checker reads the imports above, and refuses any other name
    __getattr__, __dir__, __all__ = attach(__name__, __file__)
