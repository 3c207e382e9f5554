"""properties: FACADE DOCSTRING."""

from __future__ import annotations

from typing import TYPE_CHECKING

from verification._lazy import attach

if TYPE_CHECKING:
    from verification.properties._closed_loop import CONTROLLER as CONTROLLER
    from verification.properties._closed_loop import KERNEL as KERNEL
    from verification.properties._closed_loop import Implementation as Implementation
    from verification.properties._closed_loop import kernel_alpha as kernel_alpha
    from verification.properties._closed_loop import state_signals as state_signals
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
    from verification.properties._trace import v2_rounding as v2_rounding
    from verification.properties._trace import with_series as with_series
    from verification.properties._verdict import Verdict as Verdict
    from verification.properties._verdict import not_applicable as not_applicable

__getattr__, __dir__, __all__ = attach(__name__, __file__)
