"""rechecks: FACADE DOCSTRING."""

from __future__ import annotations

from typing import TYPE_CHECKING

from verification._lazy import attach

if TYPE_CHECKING:
    from verification.rechecks._audit import AUDIT_NEAR_STATES as AUDIT_NEAR_STATES
    from verification.rechecks._audit import AUDIT_STATES as AUDIT_STATES
    from verification.rechecks._audit import Audit as Audit
    from verification.rechecks._audit import harness_failure as harness_failure
    from verification.rechecks._audit import interrupted_by as interrupted_by
    from verification.rechecks._audit import judged_run as judged_run
    from verification.rechecks._audit import judged_states as judged_states
    from verification.rechecks._audit import run_states as run_states
    from verification.rechecks._counterexample import BLOW_UP_GROWTH as BLOW_UP_GROWTH
    from verification.rechecks._counterexample import BLOW_UP_WINDOW as BLOW_UP_WINDOW
    from verification.rechecks._counterexample import CONFIRM_ATOL as CONFIRM_ATOL
    from verification.rechecks._counterexample import (
        CONFIRM_EVALUATIONS_PER_SECOND as CONFIRM_EVALUATIONS_PER_SECOND,
    )
    from verification.rechecks._counterexample import CONFIRM_FLOOR as CONFIRM_FLOOR
    from verification.rechecks._counterexample import CONFIRM_RTOL as CONFIRM_RTOL
    from verification.rechecks._counterexample import ENERGY_SIGNALS as ENERGY_SIGNALS
    from verification.rechecks._counterexample import KINDS as KINDS
    from verification.rechecks._counterexample import NEAR_BARRIER as NEAR_BARRIER
    from verification.rechecks._counterexample import NEAR_STATES as NEAR_STATES
    from verification.rechecks._counterexample import PREFIX_SLACK as PREFIX_SLACK
    from verification.rechecks._counterexample import Confirmation as Confirmation
    from verification.rechecks._counterexample import CounterexampleError as CounterexampleError
    from verification.rechecks._counterexample import Faithfulness as Faithfulness
    from verification.rechecks._counterexample import Replayed as Replayed
    from verification.rechecks._counterexample import along_the_run as along_the_run
    from verification.rechecks._counterexample import check_faithful as check_faithful
    from verification.rechecks._counterexample import confirm as confirm
    from verification.rechecks._counterexample import confirming_trace as confirming_trace
    from verification.rechecks._counterexample import counterexample_json as counterexample_json
    from verification.rechecks._counterexample import field_mismatch as field_mismatch
    from verification.rechecks._counterexample import field_mismatch_at as field_mismatch_at
    from verification.rechecks._counterexample import load as load
    from verification.rechecks._counterexample import (
        near_barrier_mismatch_at as near_barrier_mismatch_at,
    )
    from verification.rechecks._counterexample import near_states as near_states
    from verification.rechecks._counterexample import outcome_of as outcome_of
    from verification.rechecks._counterexample import replay as replay
    from verification.rechecks._counterexample import scenario_from_json as scenario_from_json
    from verification.rechecks._counterexample import scenario_to_json as scenario_to_json
    from verification.rechecks._counterexample import violation_kind as violation_kind

if not TYPE_CHECKING:  # a type checker reads the imports above, and refuses any other name
    __getattr__, __dir__, __all__ = attach(__name__, __file__)
