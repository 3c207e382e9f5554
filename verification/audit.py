"""The audit: is the fast path faithful where nothing was violated?

Every verdict of a search rests on the compiled kernel (:mod:`verification._kernel`), which is a
second implementation of ``controller/``. Confirmed violations are re-run on ``controller/``
(:func:`verification.counterexample.check_faithful`), but a ``holds`` is not: a defect of the
kernel that moves the loop without breaking a claim (a reference with its phase mirrored, a
gain read from the wrong axis) would hold everywhere. So every example a search or the i.i.d.
phase simulates is audited: at :data:`AUDIT_STATES` of its accepted states (spread evenly over
the run) and at the states its state properties were judged at, ``controller/``'s field is
compared with the kernel's against the rounding bound of
:func:`verification._kernel.field_rounding` (:func:`verification.counterexample.field_mismatch_at`).
These are field evaluations, not re-simulations: a few hundred kernel calls per example.

Two implementations of the same equations differ by rounding, within the bound; every planted
defect of the kernel (:data:`verification.mutants.HARNESS_DEFECTS`) exceeds it by orders of
magnitude wherever it acts. A state beyond the bound is a defect of the harness: the check's
properties that rest on the kernel alone become ``harness defect`` (exit 3).

The mutant laws exist on the fast path only, on purpose; they are not audited.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from controller import Scenario, law_named
from verification.counterexample import NEAR_BARRIER, field_mismatch_at, scenario_to_json
from verification.simulation import Trace

Array = NDArray[np.float64]

#: Accepted states of each audited run whose fields are compared, spread evenly over it.
AUDIT_STATES = 4


def run_states(trace: Trace) -> tuple[Array, Array]:
    """:data:`AUDIT_STATES` of a run's accepted states, evenly spaced by step among those not
    within reach of the barrier's rounding (:data:`verification.counterexample.NEAR_BARRIER`),
    as ``(t, y)``."""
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
    agree. ``skipped`` counts states no field could be compared at (within reach of the
    barrier, where the joint angles cannot resolve the state).
    """

    examples: int = 0
    states: int = 0
    skipped: int = 0
    worst: float = 0.0
    worst_example: dict[str, Any] | None = None
    seen: set[Scenario] = field(default_factory=set, repr=False)

    @property
    def disagrees(self) -> bool:
        """Whether some state's fields differ by more than rounding."""
        return not self.worst <= 1.0

    def add(self, scenario: Scenario, t: Array, y: Array) -> None:
        """Compare both implementations' fields at ``(t, y)`` of ``scenario`` (once per
        scenario and set of states; not for a mutant law, which only the kernel runs)."""
        if law_named(scenario.law).mutation or not len(t):
            return
        if scenario not in self.seen:
            self.seen.add(scenario)
            self.examples += 1
        share, compared, skipped = field_mismatch_at(scenario, t, y)
        self.states += compared
        self.skipped += skipped
        if not share <= self.worst:
            self.worst = share
            self.worst_example = scenario_to_json(scenario)

    def to_json(self) -> dict[str, Any]:
        """The ``audit`` entry of ``summary.json``."""
        return {
            "examples": self.examples,
            "states": self.states,
            "skipped": self.skipped,
            "worst": self.worst if math.isfinite(self.worst) else "inf",
            "verdict": "disagrees" if self.disagrees else "agrees",
            "worst_example": self.worst_example if self.disagrees else None,
            "states_per_run": AUDIT_STATES,
        }

    def describe(self) -> str:
        """One line for ``check``'s output."""
        worst = f"{self.worst:.2g}" if math.isfinite(self.worst) else "inf"
        verdict = "DISAGREE" if self.disagrees else "agree"
        return (
            f"audit: kernel and controller/ fields {verdict} at {self.states:,} states of "
            f"{self.examples:,} examples ({self.skipped} within reach of the barrier not "
            f"compared); largest difference {worst} of the rounding bound"
        )
