"""The audit: is the fast path faithful where nothing was violated?

Every verdict of a search rests on the compiled kernel (:mod:`verification.fastpath._kernel`), which
is a second implementation of ``controller/``. Confirmed violations are re-run on ``controller/``
(:func:`verification.rechecks.check_faithful`), but a ``holds`` is not: a defect of the
kernel that moves the loop without breaking a claim (a reference with its phase mirrored, a
gain read from the wrong axis) would hold everywhere. So every example a search or the i.i.d.
phase simulates is audited: at :data:`AUDIT_STATES` of its accepted states (spread evenly over
the run) and at the states its state properties were judged at, ``controller/``'s field is
compared with the kernel's against the rounding bound of
:func:`verification.fastpath._kernel.field_rounding`
(:func:`verification.rechecks.field_mismatch_at`). These are field evaluations, not re-simulations:
a few hundred kernel calls per example.

Two implementations of the same equations differ by rounding, within the bound; every planted
defect of the kernel (:data:`verification.fastpath.HARNESS_DEFECTS`) exceeds it by orders of
magnitude wherever it acts. A state beyond the bound is a defect of the harness: the check's
properties that rest on the kernel alone become ``harness defect`` (exit 3).

The mutant laws exist on the fast path only, on purpose; they are not audited.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from controller import Scenario, law_named
from verification import properties
from verification.properties import Verdict, stl
from verification.rechecks._faithful import (
    NEAR_BARRIER,
    field_mismatch_at,
    near_barrier_mismatch_at,
    near_states,
)
from verification.rechecks._json import scenario_to_json
from verification.scenarios import SampledStates
from verification.simulation import IncompleteRun, Trace, simulate

Array = NDArray[np.float64]

#: Accepted states of each audited run whose fields are compared, spread evenly over it.
AUDIT_STATES = 4
#: Of a run that came within :data:`verification.rechecks.NEAR_BARRIER` of the barrier
#: in the gap coordinates, the states there compared in ball arithmetic besides (the deepest
#: among them).
AUDIT_NEAR_STATES = 2


def run_states(trace: Trace) -> tuple[Array, Array]:
    """:data:`AUDIT_STATES` of a run's accepted states, evenly spaced by step, as ``(t, y)``.

    They are taken among those not within reach of the barrier's rounding
    (:data:`verification.rechecks.NEAR_BARRIER`).
    """
    far = np.flatnonzero(~(np.min(trace.gap, axis=1) < NEAR_BARRIER))  # nan is compared
    if not far.size:
        return np.empty(0), np.empty((0, 6))
    picks = far[np.unique(np.linspace(0, far.size - 1, AUDIT_STATES).round().astype(int))]
    y = np.column_stack((trace.q, trace.qdot, trace.theta_hat))[picks]
    return np.asarray(trace.t, dtype=float)[picks], y


@dataclass
class Audit:
    """The fields compared so far in one check: how many, and the worst mismatch.

    ``worst`` is in units of the rounding bound: at most 1 where the two implementations
    agree. ``near`` counts the states within reach of the barrier compared in ball arithmetic
    (:func:`verification.rechecks.near_barrier_mismatch_at`), ``skipped`` those no field
    could be compared at.
    """

    examples: int = 0
    states: int = 0
    near: int = 0
    skipped: int = 0
    worst: float = 0.0
    worst_example: dict[str, Any] | None = None
    seen: set[Scenario] = field(default_factory=set, repr=False)
    #: Runs the harness itself got wrong (:class:`verification.simulation.IncompleteRun`): what
    #: went wrong, and the scenario it went wrong on.
    defects: list[dict[str, Any]] = field(default_factory=list)

    @property
    def disagrees(self) -> bool:
        """Whether the implementations disagree, or the harness was wrong about a run.

        That is, whether some state's fields differ by more than rounding, or some run of the
        harness was not what it said it was (:meth:`flag`).
        """
        return not self.worst <= 1.0 or bool(self.defects)

    def flag(self, scenario: Scenario, reason: str) -> None:
        """Record a defect of the harness met on ``scenario``.

        Every status that rests on the fast path alone becomes ``harness defect``.
        """
        self.defects.append({"reason": reason, "scenario": scenario_to_json(scenario)})

    def add(self, scenario: Scenario, t: Array, y: Array) -> None:
        """Compare both implementations' fields at ``(t, y)`` of ``scenario``.

        This is done once per scenario and set of states; not for a mutant law, which only the
        kernel runs.
        """
        if law_named(scenario.law).mutation or not len(t):
            return
        if scenario not in self.seen:
            self.seen.add(scenario)
            self.examples += 1
        self._compare(scenario, field_mismatch_at, t, y, "comparing the fields")

    def add_near(self, scenario: Scenario, t: Array, y: Array) -> None:
        """Compare both implementations' fields in ball arithmetic, near the barrier.

        The states, within reach of the barrier, are ``y = [u, qdot, theta_hat]``. Not for a mutant
        law.
        """
        if law_named(scenario.law).mutation or not len(t):
            return
        where = "comparing the fields near the barrier"
        self.near += self._compare(scenario, near_barrier_mismatch_at, t, y, where)

    def _compare(
        self,
        scenario: Scenario,
        mismatch: Callable[[Scenario, Array, Array], tuple[float, int, int]],
        t: Array,
        y: Array,
        where: str,
    ) -> int:
        """Count one comparison (:func:`add`, :func:`add_near`); the states compared.

        A kernel that raises at the states is flagged, a defect of it.
        """
        try:
            share, compared, skipped = mismatch(scenario, t, y)
        except Exception as error:
            if interrupted_by(error):
                raise KeyboardInterrupt from error
            self.flag(scenario, f"{where}: {_raised(error)}")
            return 0
        self.states += compared
        self.skipped += skipped
        if not share <= self.worst:
            self.worst = share
            self.worst_example = scenario_to_json(scenario)
        return compared

    def to_json(self) -> dict[str, Any]:
        """The ``audit`` entry of ``summary.json`` (``defects`` only where there are some)."""
        entry = {
            "examples": self.examples,
            "states": self.states,
            "near_barrier_states": self.near,
            "skipped": self.skipped,
            "worst": self.worst if math.isfinite(self.worst) else "inf",
            "verdict": "disagrees" if self.disagrees else "agrees",
            "worst_example": self.worst_example if not self.worst <= 1.0 else None,
            "states_per_run": AUDIT_STATES,
        }
        return {**entry, "defects": self.defects} if self.defects else entry

    def describe(self) -> str:
        """One line for ``check``'s output."""
        worst = f"{self.worst:.2g}" if math.isfinite(self.worst) else "inf"
        verdict = "agree" if self.worst <= 1.0 else "DISAGREE"
        line = (
            f"audit: kernel and controller/ fields {verdict} at {self.states:,} states of "
            f"{self.examples:,} examples ({self.near} of them within reach of the barrier, in "
            f"ball arithmetic; {self.skipped} not compared); largest difference {worst} of "
            "the rounding bound"
        )
        if self.defects:
            line += f"; HARNESS DEFECT in {len(self.defects)} run(s): {self.defects[0]['reason']}"
        return line


def interrupted_by(error: BaseException) -> bool:
    """Whether ``error`` is an interrupt, or was raised by one.

    A ``SIGINT`` or ``SIGTERM`` that lands inside a compiled call surfaces as numba's
    ``SystemError`` (a result "with an exception set"), with the ``KeyboardInterrupt`` in its chain.
    """
    seen: set[int] = set()
    while error is not None and id(error) not in seen:
        if isinstance(error, KeyboardInterrupt):
            return True
        seen.add(id(error))
        error = error.__cause__ or error.__context__  # type: ignore[assignment]
    return False


def judged_run(
    audit: Audit | None,
    scenario: Scenario,
    names: tuple[str, ...],
    until: float | None = None,
    requirements: tuple[stl.Requirement, ...] = (),
) -> tuple[Trace | None, dict[str, Verdict]]:
    """Simulate ``scenario`` on the fast path, audit the run and judge trace properties on it.

    It runs up to ``until`` and judges the trace properties ``names`` (the STL ``requirements``
    among them).

    A run the harness got wrong judges nothing: one that says it covered an interval it did
    not (:class:`verification.simulation.IncompleteRun`), or one that raised (a division by
    zero inside the compiled integrator: a valid scenario, refused by nothing, that the fast
    path cannot run). It is flagged in the ``audit`` with the scenario (every status resting on
    the fast path becomes ``harness defect``) and each property is ``inconclusive`` with the
    reason. An interrupt stays an interrupt (:func:`interrupted_by`).
    """
    try:
        trace = simulate(scenario, until=until)
    except Exception as error:
        if interrupted_by(error):
            raise KeyboardInterrupt from error
        return None, _unjudged(audit, scenario, names, harness_failure(error))
    if audit is not None:
        audit.add(scenario, *run_states(trace))
        audit.add_near(scenario, *near_states(trace, AUDIT_NEAR_STATES))
    return trace, properties.check_trace(trace, names, requirements)


def judged_states(
    audit: Audit | None, scenario: Scenario, states: SampledStates, names: tuple[str, ...]
) -> dict[str, Verdict]:
    """The state properties ``names`` at ``states``, audited.

    As :func:`judged_run`, a kernel that raises there judges nothing and is flagged.
    """
    if audit is not None:
        audit.add(scenario, states.t, states.y)
    try:
        return properties.check_states(scenario, states, names)
    except Exception as error:
        if interrupted_by(error):
            raise KeyboardInterrupt from error
        return _unjudged(audit, scenario, names, harness_failure(error))


def _unjudged(
    audit: Audit | None, scenario: Scenario, names: tuple[str, ...], reason: str
) -> dict[str, Verdict]:
    """Flag a run or states the harness got wrong, and judge nothing on them."""
    if audit is not None:
        audit.flag(scenario, reason)
    return {
        n: Verdict(n, "inconclusive", math.inf, math.nan, f"not judged: {reason}") for n in names
    }


def _raised(error: Exception) -> str:
    """A run that raised, in words."""
    return f"the run raised {type(error).__name__}: {error} (a defect of the harness)"


def harness_failure(error: Exception) -> str:
    """What a run of the harness that raised ``error`` was, in words (for a re-check)."""
    return str(error) if isinstance(error, IncompleteRun) else _raised(error)
