"""Transitional: the names tests still import from the module the properties were split out of.

The properties live in ``_verdict``, ``_tolerances``, ``_trace``, ``_closed_loop``, ``_proof``
and ``_states``; the package's facade is their public surface. Tests outside this package's
split (``test_designs``, ``test_counterexample``, ``test_recording``, ``test_stl``,
``test_catalog``, ``test_search``, ``test_iid``, ``test_strategies``, ``test_coverage``,
``test_cli``) still import this module; once they import the facade (or, for ``_signals`` and
``_pairs``, ``_closed_loop``), this module goes.
"""

from __future__ import annotations

from verification.properties._closed_loop import _pairs as _pairs
from verification.properties._closed_loop import _signals as _signals
from verification.properties._closed_loop import kernel_alpha as kernel_alpha
from verification.properties._proof import proof_margins as proof_margins
from verification.properties._states import STATE_RECHECK as STATE_RECHECK
from verification.properties._states import check_states as check_states
from verification.properties._states import recheck_states as recheck_states
from verification.properties._tolerances import C1_OFFSET as C1_OFFSET
from verification.properties._tolerances import FD_STEP as FD_STEP
from verification.properties._trace import barrier as barrier
from verification.properties._trace import check_trace as check_trace
from verification.properties._trace import constraint as constraint
from verification.properties._trace import region as region
from verification.properties._trace import requirement as requirement
from verification.properties._verdict import Verdict as Verdict
