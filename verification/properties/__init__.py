"""The paper's claims as checks: each returns a :class:`Verdict` with a margin.

Trace properties read a simulated run (:func:`check_trace`), state properties sampled states
of the closed loop (:func:`check_states`, the proof's steps (19)–(32) among them); Properties
1–3 of the plant are checked on its workspace. STL requirements (:mod:`.stl`) are trace
properties a check is given; :mod:`.approach` decides whether a stop at the barrier is a
crossing, from the field alone.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from verification._lazy import attach

if TYPE_CHECKING:
    from verification.properties._closed_loop import CONTROLLER as CONTROLLER
    from verification.properties._closed_loop import KERNEL as KERNEL
    from verification.properties._closed_loop import Implementation as Implementation
    from verification.properties._closed_loop import kernel_alpha as kernel_alpha
    from verification.properties._closed_loop import state_signals as state_signals
    from verification.properties._plant import MX_DOT_STEP as MX_DOT_STEP
    from verification.properties._plant import ROUNDING_SAFETY as ROUNDING_SAFETY
    from verification.properties._plant import SPEEDS as SPEEDS
    from verification.properties._plant import UNIT_ROUNDOFF as UNIT_ROUNDOFF
    from verification.properties._plant import WORKSPACE_CHECKS as WORKSPACE_CHECKS
    from verification.properties._plant import WORKSPACE_DRAWS as WORKSPACE_DRAWS
    from verification.properties._plant import WORKSPACE_GRID as WORKSPACE_GRID
    from verification.properties._plant import WORKSPACE_SPEED as WORKSPACE_SPEED
    from verification.properties._plant import NumericalResult as NumericalResult
    from verification.properties._plant import Workspace as Workspace
    from verification.properties._plant import property_1 as property_1
    from verification.properties._plant import property_2 as property_2
    from verification.properties._plant import property_3 as property_3
    from verification.properties._plant import random_workspace as random_workspace
    from verification.properties._plant import workspace as workspace
    from verification.properties._proof import COUPLING_STEP as COUPLING_STEP
    from verification.properties._proof import proof_margins as proof_margins
    from verification.properties._proof import proof_steps as proof_steps
    from verification.properties._states import STATE_RECHECK as STATE_RECHECK
    from verification.properties._states import alpha_c1 as alpha_c1
    from verification.properties._states import check_states as check_states
    from verification.properties._states import recheck_states as recheck_states
    from verification.properties._tolerances import C1_OFFSET as C1_OFFSET
    from verification.properties._tolerances import C1_TOLERANCE as C1_TOLERANCE
    from verification.properties._tolerances import FD_STEP as FD_STEP
    from verification.properties._tolerances import FD_TOLERANCE as FD_TOLERANCE
    from verification.properties._tolerances import ROUNDING as ROUNDING
    from verification.properties._tolerances import SAFETY as SAFETY
    from verification.properties._tolerances import position_size as position_size
    from verification.properties._trace import (
        admissible_outside_region as admissible_outside_region,
    )
    from verification.properties._trace import barrier as barrier
    from verification.properties._trace import bounded as bounded
    from verification.properties._trace import check_trace as check_trace
    from verification.properties._trace import constraint as constraint
    from verification.properties._trace import convergence as convergence
    from verification.properties._trace import lyapunov as lyapunov
    from verification.properties._trace import region as region
    from verification.properties._trace import requirement as requirement
    from verification.properties._trace import trace_verdict as trace_verdict
    from verification.properties._trace import v2_rounding as v2_rounding
    from verification.properties._trace import with_series as with_series
    from verification.properties._verdict import Verdict as Verdict
    from verification.properties._verdict import not_applicable as not_applicable

if not TYPE_CHECKING:  # a type checker reads the imports above, and refuses any other name
    __getattr__, __dir__, __all__ = attach(__name__, __file__)
