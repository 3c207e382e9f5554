"""The check: Hypothesis searches for the claims' violations, then re-checks and records them.

:func:`run_check` runs one search per property around a base scenario (every example judged
once, on every property), re-checks what it found, and returns the :class:`CheckSummary` that
is ``summary.json`` (read back by :class:`Summary`); the status algebra that names each
property's outcome is public (:func:`status_of`, :func:`property_status`). The feasible sets of
initial positions and the kill campaign of the planted defects are searches too.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from verification._lazy import attach

if TYPE_CHECKING:
    from verification.search._check import Check as Check
    from verification.search._check import Violation as Violation
    from verification.search._check import run_check as run_check
    from verification.search._coverage import BINS as BINS
    from verification.search._coverage import CHOICES as CHOICES
    from verification.search._coverage import coverage as coverage
    from verification.search._coverage import state_coverage as state_coverage
    from verification.search._feasible import BASELINE as BASELINE
    from verification.search._feasible import BISECTIONS as BISECTIONS
    from verification.search._feasible import EDGE as EDGE
    from verification.search._feasible import GRID as GRID
    from verification.search._feasible import AreaEstimate as AreaEstimate
    from verification.search._feasible import Feasible as Feasible
    from verification.search._feasible import feasible as feasible
    from verification.search._feasible import kept as kept
    from verification.search._feasible import kept_by_trace as kept_by_trace
    from verification.search._feasible import load_map_integrator as load_map_integrator
    from verification.search._feasible import row_area as row_area
    from verification.search._feasible import start_pool as start_pool
    from verification.search._feasible import to_json as to_json
    from verification.search._feasible import torque_series_to_json as torque_series_to_json
    from verification.search._hypothesis import without_local_constants as without_local_constants
    from verification.search._kill import INTERRUPT_DELAYS as INTERRUPT_DELAYS
    from verification.search._kill import MUTANT_PROPERTIES as MUTANT_PROPERTIES
    from verification.search._kill import KillRow as KillRow
    from verification.search._kill import KillTable as KillTable
    from verification.search._kill import kill_mutants as kill_mutants
    from verification.search._persist import Shown as Shown
    from verification.search._persist import amend as amend
    from verification.search._persist import write_shown as write_shown
    from verification.search._results import PAPER_DESIGN as PAPER_DESIGN
    from verification.search._results import CheckSummary as CheckSummary
    from verification.search._results import Counterexample as Counterexample
    from verification.search._results import PropertyEntry as PropertyEntry
    from verification.search._results import PropertyResult as PropertyResult
    from verification.search._results import Summary as Summary
    from verification.search._results import SummaryError as SummaryError
    from verification.search._results import versions as versions
    from verification.search._status import JUDGED_SHARE as JUDGED_SHARE
    from verification.search._status import KERNEL_ONLY as KERNEL_ONLY
    from verification.search._status import REQUIREMENT_JUDGED_SHARE as REQUIREMENT_JUDGED_SHARE
    from verification.search._status import Tally as Tally
    from verification.search._status import audited as audited
    from verification.search._status import judged_enough as judged_enough
    from verification.search._status import judged_shares as judged_shares
    from verification.search._status import property_status as property_status
    from verification.search._status import status_of as status_of
    from verification.search._torque_need import TorqueNeed as TorqueNeed
    from verification.search._torque_need import torque_need as torque_need
    from verification.search._torque_need import torque_need_on as torque_need_on
    from verification.search._torque_need import torque_need_to_json as torque_need_to_json

if not TYPE_CHECKING:  # a type checker reads the imports above, and refuses any other name
    __getattr__, __dir__, __all__ = attach(__name__, __file__)
