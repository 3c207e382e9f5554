"""Is a violation a numerical artifact?

Re-simulate it on the same compiled right-hand side at a tighter tolerance by DOP853
(:func:`confirm`), and name the outcome (:data:`OUTCOMES`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from controller import (
    Scenario,
    law_named,
)
from controller.designs import design_of
from verification import catalog, properties
from verification.properties import stl
from verification.rechecks._kinds import _at_the_barrier
from verification.scenarios import SampledStates
from verification.simulation import Trace, simulate

Array = NDArray[np.float64]

#: While the failure of a claim at every instant (:data:`catalog.INSTANT_PROPERTIES`) is
#: shrunk, a candidate runs only up to twice the latest violation time plus ``PREFIX_SLACK``
#: seconds; the minimal example is then judged over the whole horizon and re-checked
#: (:func:`confirm`) on the same prefix first, and so is a replayed one (:func:`replay`).
PREFIX_SLACK = 0.1

#: Tolerances of the confirming run.
CONFIRM_RTOL, CONFIRM_ATOL = 1e-10, 1e-12
#: Evaluation budget of the confirming run per simulated second (at least ``CONFIRM_FLOOR``):
#: twenty times the ~2,000 per second a run of the paper's scenarios needs at these
#: tolerances, so that only a run that crawls toward the barrier spends it.
CONFIRM_EVALUATIONS_PER_SECOND, CONFIRM_FLOOR = 40_000, 100_000


@dataclass(frozen=True)
class Confirmation:
    """The independent re-check of a violation; ``outcome`` is a key of :data:`OUTCOMES`."""

    outcome: str
    margin: float
    time: float
    method: str
    detail: str

    @property
    def confirmed(self) -> bool:
        """Whether the re-check reproduced the violation."""
        return self.outcome == "confirmed"


def _mutant(scenario: Scenario) -> bool:
    return law_named(scenario.law).mutation != 0


def confirming_trace(
    scenario: Scenario,
    *,
    independent: bool = False,
    on_step: Callable[[float], None] | None = None,
) -> Trace:
    """The scenario under scipy's DOP853 at the confirming tolerances and budget.

    By default on the fast path's compiled right-hand side (the artifact question: the same
    equations under an independent, tighter integrator), for a design with a barrier in the
    gap coordinates against the rescaled time (:func:`verification.fastpath._kernel.rescaled`),
    which follow an approach to the barrier however close it comes; with ``independent``, on the
    ``controller/`` implementation in the joint coordinates (the faithfulness question).
    """
    budget = max(CONFIRM_FLOOR, int(CONFIRM_EVALUATIONS_PER_SECOND * scenario.horizon))
    gap = not independent and design_of(scenario).has_barrier
    return simulate(
        scenario,
        method="DOP853",
        rtol=CONFIRM_RTOL,
        atol=CONFIRM_ATOL,
        max_steps=budget,
        compiled_rhs=not independent,
        on_step=on_step,
        coordinates="gap" if gap else "joint",
    )


def confirm(
    scenario: Scenario,
    name: str,
    states: SampledStates | None = None,
    on_step: Callable[[float], None] | None = None,
    until: float | None = None,
    at: float | None = None,
    requirement: stl.Requirement | None = None,
) -> tuple[Confirmation, Trace | None]:
    """Is the violation a numerical artifact? Re-check it; see the module docstring.

    Trace properties are re-simulated on the compiled right-hand side by DOP853 at
    :data:`CONFIRM_RTOL` (``on_step`` sees each accepted step); state properties are
    re-differenced with another step (:data:`STATE_RECHECK`). For a claim at every instant
    (:data:`catalog.INSTANT_PROPERTIES`) the re-check covers ``[0, until]`` first: a
    violation there is one of the whole run. Whatever it does not confirm is re-checked over
    the whole horizon. A re-check that did not get as far as the violation's time ``at`` (the
    fast path's) calls nothing ``spurious``: its outcome is ``inconclusive``. ``requirement``
    is the STL requirement ``name`` is, for one.
    """
    if name in catalog.STATE_PROPERTIES:
        if states is None:
            raise ValueError(f"{name} needs the sampled states of the violation")
        method, verdict = properties.recheck_states(scenario, states, name)
        outcome = "confirmed" if verdict.violated else "spurious"
        return Confirmation(outcome, verdict.margin, verdict.time, method, verdict.detail), None
    if until is not None and name in catalog.INSTANT_PROPERTIES and until < scenario.horizon:
        prefix = confirming_trace(replace(scenario, horizon=until), on_step=on_step)
        found = _judge(prefix, name, f"compiled rhs, over [0, {until:.4g}] s", None, requirement)
        if found.outcome in ("confirmed", "unresolvable"):
            return found, prefix
    trace = confirming_trace(scenario, on_step=on_step)
    return _judge(trace, name, "compiled rhs", at, requirement), trace


def _judge(
    trace: Trace,
    name: str,
    rhs: str,
    at: float | None = None,
    requirement: stl.Requirement | None = None,
) -> Confirmation:
    """The re-check's outcome for trace property ``name`` on a confirming ``trace``.

    The property is ``name`` (the STL ``requirement``, for one); a trace that ended before ``at``
    (the violation's time) shows no artifact.
    """
    verdict = properties.trace_verdict(trace, name, requirement)
    method = f"DOP853 rtol={CONFIRM_RTOL:g} ({rhs})"
    end = float(trace.t[-1])
    if verdict.status == "inconclusive":
        outcome, detail = "inconclusive", f"{verdict.detail}; the re-check ended: {trace.status}"
    elif not verdict.violated and at is not None and not end >= at:
        outcome = "inconclusive"
        detail = (
            f"{verdict.detail}: the re-check ended at t = {end:.6g} s, before the violation's "
            f"t = {at:.6g} s, and shows nothing about it"
        )
    elif not verdict.violated:
        outcome = "spurious"
        detail = (
            f"{verdict.detail}: not violated at rtol {CONFIRM_RTOL:g} (margin {verdict.margin:.4g})"
        )
    else:
        outcome, detail = "confirmed", verdict.detail
        if name in ("barrier", "constraint"):
            outcome, why = _at_the_barrier(trace, verdict)
            detail = f"{detail}; {why}" if why else detail
    return Confirmation(outcome, verdict.margin, verdict.time, method, detail)


@dataclass(frozen=True)
class Faithfulness:
    """Is the fast path faithful? A confirmed violation re-run on ``controller/``.

    ``verdict`` is ``agrees`` (the independent implementation violates the property too),
    ``disagrees`` (it does not: a defect of the harness, never a finding about the paper),
    ``inconclusive`` (its run ended early) or ``not checked`` (with the reason).
    """

    verdict: str
    method: str
    detail: str


def outcome_of(confirmation: Confirmation, faithfulness: Faithfulness) -> str:
    """The violation's outcome (:data:`OUTCOMES`).

    It is ``disagreement`` when the implementations disagree, else the artifact re-check's.
    """
    return "disagreement" if faithfulness.verdict == "disagrees" else confirmation.outcome
