"""The re-checks of a violation and of the fast path itself.

Is a violation a numerical artifact (:func:`confirm`: an independent integrator, tighter)? Is
the fast path faithful to ``controller/`` (:func:`check_faithful`, and the :class:`Audit` of
every run a search makes)? What did the run do (:func:`violation_kind`)? A counterexample is
written as JSON that :func:`replay` runs again through the same re-checks. Is the violation
certain, whatever the rounding and truncation (:func:`certify`: a validated integration on
balls, :func:`enclose`)?
"""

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
    from verification.rechecks._certify import AT_THE_BARRIER as AT_THE_BARRIER
    from verification.rechecks._certify import CERTIFIABLE as CERTIFIABLE
    from verification.rechecks._certify import CERTIFICATE_OUTCOMES as CERTIFICATE_OUTCOMES
    from verification.rechecks._certify import CERTIFY_BUDGET as CERTIFY_BUDGET
    from verification.rechecks._certify import CERTIFY_MAX_WIDTH as CERTIFY_MAX_WIDTH
    from verification.rechecks._certify import CONTINUITY_BALL as CONTINUITY_BALL
    from verification.rechecks._certify import Certificate as Certificate
    from verification.rechecks._certify import certify as certify
    from verification.rechecks._certify import certify_all as certify_all
    from verification.rechecks._certify import certify_run as certify_run
    from verification.rechecks._certify import field_jump as field_jump
    from verification.rechecks._certify import write_certificate as write_certificate
    from verification.rechecks._confirm import CONFIRM_ATOL as CONFIRM_ATOL
    from verification.rechecks._confirm import (
        CONFIRM_EVALUATIONS_PER_SECOND as CONFIRM_EVALUATIONS_PER_SECOND,
    )
    from verification.rechecks._confirm import CONFIRM_FLOOR as CONFIRM_FLOOR
    from verification.rechecks._confirm import CONFIRM_RTOL as CONFIRM_RTOL
    from verification.rechecks._confirm import PREFIX_SLACK as PREFIX_SLACK
    from verification.rechecks._confirm import Confirmation as Confirmation
    from verification.rechecks._confirm import Faithfulness as Faithfulness
    from verification.rechecks._confirm import confirm as confirm
    from verification.rechecks._confirm import confirming_trace as confirming_trace
    from verification.rechecks._confirm import outcome_of as outcome_of
    from verification.rechecks._faithful import NEAR_BARRIER as NEAR_BARRIER
    from verification.rechecks._faithful import NEAR_STATES as NEAR_STATES
    from verification.rechecks._faithful import along_the_run as along_the_run
    from verification.rechecks._faithful import check_faithful as check_faithful
    from verification.rechecks._faithful import field_mismatch as field_mismatch
    from verification.rechecks._faithful import field_mismatch_at as field_mismatch_at
    from verification.rechecks._faithful import near_barrier_mismatch_at as near_barrier_mismatch_at
    from verification.rechecks._faithful import near_states as near_states
    from verification.rechecks._json import scenario_from_json as scenario_from_json
    from verification.rechecks._json import scenario_to_json as scenario_to_json
    from verification.rechecks._kinds import BLOW_UP_GROWTH as BLOW_UP_GROWTH
    from verification.rechecks._kinds import BLOW_UP_WINDOW as BLOW_UP_WINDOW
    from verification.rechecks._kinds import ENERGY_SIGNALS as ENERGY_SIGNALS
    from verification.rechecks._kinds import KINDS as KINDS
    from verification.rechecks._kinds import violation_kind as violation_kind
    from verification.rechecks._replay import CounterexampleError as CounterexampleError
    from verification.rechecks._replay import Replayed as Replayed
    from verification.rechecks._replay import counterexample_json as counterexample_json
    from verification.rechecks._replay import load as load
    from verification.rechecks._replay import replay as replay
    from verification.rechecks._validated import ENCLOSE_MAX_STEP as ENCLOSE_MAX_STEP
    from verification.rechecks._validated import ENCLOSE_MIN_STEP as ENCLOSE_MIN_STEP
    from verification.rechecks._validated import ENCLOSE_ORDER as ENCLOSE_ORDER
    from verification.rechecks._validated import ENCLOSE_PRECISION as ENCLOSE_PRECISION
    from verification.rechecks._validated import ENCLOSE_RELATIVE as ENCLOSE_RELATIVE
    from verification.rechecks._validated import ENCLOSE_TOLERANCE as ENCLOSE_TOLERANCE
    from verification.rechecks._validated import Tube as Tube
    from verification.rechecks._validated import enclose as enclose

if not TYPE_CHECKING:  # a type checker reads the imports above, and refuses any other name
    __getattr__, __dir__, __all__ = attach(__name__, __file__)
