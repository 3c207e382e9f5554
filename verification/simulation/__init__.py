"""Simulation: a scenario's closed loop run over its horizon, as a :class:`Trace`.

:func:`simulate` runs the compiled fast path, or a ``scipy.integrate`` solver over
``controller/`` (the reference path); the trace holds every signal of the controller and the
proof at every accepted step, and the status and reason of how the run ended. ``controller/``'s
field in ball arithmetic (:func:`rescaled_field`) answers next to the barrier, where double
precision cannot.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from verification._lazy import attach

if TYPE_CHECKING:
    from verification.simulation._extended import GUARD_BITS as GUARD_BITS
    from verification.simulation._extended import MAX_BITS as MAX_BITS
    from verification.simulation._extended import bits_for as bits_for
    from verification.simulation._extended import rescaled_field as rescaled_field
    from verification.simulation._reference import RESOLUTION_REASON as RESOLUTION_REASON
    from verification.simulation._reference import SOLVERS as SOLVERS
    from verification.simulation._reference import ReferenceRun as ReferenceRun
    from verification.simulation._reference import compiled_field as compiled_field
    from verification.simulation._reference import gap_state as gap_state
    from verification.simulation._reference import integrate as integrate
    from verification.simulation._run import DEFAULT_ATOL as DEFAULT_ATOL
    from verification.simulation._run import DEFAULT_RTOL as DEFAULT_RTOL
    from verification.simulation._run import REFERENCE_METHODS as REFERENCE_METHODS
    from verification.simulation._run import STATE_BOUND as STATE_BOUND
    from verification.simulation._run import STEP_BUDGET as STEP_BUDGET
    from verification.simulation._run import IncompleteRun as IncompleteRun
    from verification.simulation._run import Outcome as Outcome
    from verification.simulation._run import Status as Status
    from verification.simulation._run import Trace as Trace
    from verification.simulation._run import fast_run as fast_run
    from verification.simulation._run import fast_run_from as fast_run_from
    from verification.simulation._run import position_deviation as position_deviation
    from verification.simulation._run import reaches as reaches
    from verification.simulation._run import simulate as simulate
    from verification.simulation._run import with_controller_signals as with_controller_signals

if not TYPE_CHECKING:  # a type checker reads the imports above, and refuses any other name
    __getattr__, __dir__, __all__ = attach(__name__, __file__)
