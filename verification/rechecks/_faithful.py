"""Is the fast path faithful?

Re-run a confirmed violation on ``controller/`` (:func:`check_faithful`) and compare the two
implementations' fields, in double precision and, next to the barrier, in ball arithmetic.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from controller import (
    Scenario,
    vector_field,
)
from controller.designs import design_of
from verification import catalog, fastpath, properties
from verification.fastpath import fast_path
from verification.properties import stl
from verification.rechecks._confirm import (
    Confirmation,
    Faithfulness,
    _judge,
    _mutant,
    confirming_trace,
)
from verification.scenarios import SampledStates
from verification.simulation import Trace, with_controller_signals

Array = NDArray[np.float64]


def check_faithful(
    scenario: Scenario,
    name: str,
    confirmation: Confirmation,
    confirming: Trace | None = None,
    *,
    independent: bool = False,
    on_step: Callable[[float], None] | None = None,
    states: SampledStates | None = None,
    requirement: stl.Requirement | None = None,
) -> Faithfulness:
    """Is the fast path faithful to ``controller/`` on a confirmed violation of ``name``?

    The property is ``name`` (the STL ``requirement``, for one).

    A state property is re-evaluated at the same ``states`` on ``controller/``'s own ``alpha``,
    ``g``, ``V1``, ``V2`` and field (:data:`verification.properties.CONTROLLER`): if it holds
    there, the two implementations disagree. A trace property is answered along the
    confirming run when one is given (:func:`along_the_run`): if the two implementations'
    fields agree to rounding at every state it visited and ``controller/``'s own signals
    violate the property there too, they agree. Otherwise, or with ``independent``, the
    scenario is re-simulated on ``controller/`` (DOP853 at the confirming tolerances) and that
    run decides: ``disagrees`` is a defect of the harness.
    """
    if _mutant(scenario):
        return Faithfulness(
            "not checked", "", f"{scenario.law} is planted in the fast path only, on purpose"
        )
    if not confirmation.confirmed:
        return _fields_along(confirming, confirmation.outcome)
    if name in catalog.STATE_PROPERTIES:
        if states is None:
            raise ValueError(f"{name} needs the sampled states of the violation")
        return _faithful_at_states(scenario, name, states)
    if confirming is not None and not independent:
        along = along_the_run(confirming, name, requirement)
        if along.verdict == "agrees":
            return along
    independent_run = _judge(
        confirming_trace(scenario, independent=True, on_step=on_step),
        name,
        "controller rhs",
        None,
        requirement,
    )
    if independent_run.outcome == "inconclusive":
        return Faithfulness("inconclusive", independent_run.method, independent_run.detail)
    return _independently(independent_run)


#: What ``controller/``'s own run says of a violation the fast path's re-check confirmed, by
#: that run's outcome: whether the two implementations agree, and the account in words.
_INDEPENDENT = {
    "confirmed": ("agrees", "controller/'s own run violates it too"),
    "unresolvable": (
        "agrees",
        "controller/'s own run stops at the barrier too, where neither implementation shows a "
        "crossing or an artifact; it does not contradict the fast path",
    ),
}


def _independently(run: Confirmation) -> Faithfulness:
    """The faithfulness answer of ``controller/``'s own run (not inconclusive), in one account:
    the verdict, and what that run did to give it."""
    verdict, account = _INDEPENDENT.get(
        run.outcome, ("disagrees", f"controller/'s own run does not violate it ({run.outcome})")
    )
    return Faithfulness(verdict, run.method, f"{account}: {run.detail} (margin {run.margin:.4g})")


def _fields_along(confirming: Trace | None, outcome: str) -> Faithfulness:
    """Faithfulness where the re-check did not confirm the violation.

    That outcome (``unresolvable``, ``spurious``, ``inconclusive``) rests on the kernel's field
    along the re-check, near the barrier included, so the fields are compared there
    (:func:`field_mismatch`); ``disagrees`` is a defect of the harness.
    """
    if confirming is None:
        return Faithfulness("not checked", "", f"the violation was {outcome}; no run to compare")
    share, compared, skipped, near = field_mismatch(confirming)
    method = "controller/ field along the DOP853 re-check"
    counted = (
        f"at {compared} states ({near} of them within {NEAR_BARRIER:g} of the barrier, in ball "
        f"arithmetic; {skipped} not compared)"
    )
    if not share <= 1.0:
        return Faithfulness(
            "disagrees", method, f"the fields differ by {share:.3g} times their bound {counted}"
        )
    return Faithfulness(
        "agrees",
        method,
        f"the violation was {outcome}; the fields agree within {share:.2g} of their rounding "
        f"bound {counted}",
    )


def _faithful_at_states(scenario: Scenario, name: str, states: SampledStates) -> Faithfulness:
    """A state property's violation re-evaluated on ``controller/`` at the same states."""
    method = f"{name} on controller/'s alpha, g, V1, V2 and field at the same states"
    verdict = properties.check_states(
        scenario, states, (name,), implementation=properties.CONTROLLER
    )[name]
    return Faithfulness(
        "agrees" if verdict.violated else "disagrees",
        method,
        f"controller/ {verdict.status}, margin {verdict.margin:.4g}: {verdict.detail}",
    )


#: States closer to a barrier than this (``1 - |xi|``) are not compared in double precision:
#: the joint angles carry ``x`` to about ``4 ulp(q) |dx/dq| ~ 5e-16`` m, which is ``5e-13`` of
#: the smallest limit a scenario has (``~1e-3`` m), so there the two implementations may put
#: one rounded state on either side of the barrier. Those of a run in the gap coordinates are
#: compared in ball arithmetic instead (:func:`near_barrier_mismatch_at`).
NEAR_BARRIER = 1e-12
#: The most states of one run within :data:`NEAR_BARRIER` that are compared in ball
#: arithmetic (spread evenly over them, the deepest among them): each costs a few ms.
NEAR_STATES = 16


def field_mismatch(trace: Trace) -> tuple[float, int, int, int]:
    """How far ``controller/``'s field is from the kernel's along a run, in rounding bounds.

    Both fields are evaluated at every accepted state and at the midpoint of every step
    (linear in the state: any state of the domain is a fair comparison point), in double
    precision but for those within :data:`NEAR_BARRIER` of a barrier
    (:func:`field_mismatch_at`); of those, the ones the run integrated in the gap coordinates
    are compared in ball arithmetic, up to :data:`NEAR_STATES` of them
    (:func:`near_barrier_mismatch_at`). Returns the largest share of the rounding bound, the
    states compared, those that could not be, and how many of the compared were near the
    barrier.
    """
    t = np.asarray(trace.t)
    y = np.column_stack((trace.q, trace.qdot, trace.theta_hat))
    gap = np.min(trace.gap, axis=1)
    t = np.concatenate((t, (t[1:] + t[:-1]) / 2))
    y = np.concatenate((y, (y[1:] + y[:-1]) / 2))
    gap = np.concatenate((gap, np.minimum(gap[1:], gap[:-1])))
    barrier = design_of(trace.scenario).has_barrier
    near = gap < NEAR_BARRIER if barrier else None  # nan: not
    share, compared, skipped = field_mismatch_at(trace.scenario, t, y, near)
    if near is None or not near.any():
        return share, compared, skipped, 0
    picked = near_states(trace)
    if not len(picked[0]):
        return share, compared, skipped, 0
    close, counted, _ = near_barrier_mismatch_at(trace.scenario, *picked)
    # Of the states double precision skipped, those compared in balls are skipped no more.
    return max(share, close), compared + counted, skipped - counted, counted


def near_states(trace: Trace, most: int = NEAR_STATES) -> tuple[Array, Array]:
    """Up to ``most`` accepted states of a run within :data:`NEAR_BARRIER` of its barrier.

    Only states it integrated in the gap coordinates count, each as ``(t, [u, qdot, theta_hat])``.
    They are spread evenly over them, the deepest (largest ``|u|``) always among them.
    """
    u = np.asarray(trace.u)
    rows = np.flatnonzero(
        np.all(np.isfinite(u), axis=1) & (np.min(trace.gap, axis=1) < NEAR_BARRIER)
    )
    if not rows.size:
        return np.empty(0), np.empty((0, 6))
    deepest = rows[int(np.argmax(np.max(np.abs(u[rows]), axis=1)))]
    spread = rows[np.unique(np.linspace(0, rows.size - 1, max(most - 1, 1)).round().astype(int))]
    picks = np.unique(np.append(spread, deepest))
    y = np.column_stack((u, trace.qdot, trace.theta_hat))[picks]
    return np.asarray(trace.t, dtype=float)[picks], y


def near_barrier_mismatch_at(scenario: Scenario, t: Array, y: Array) -> tuple[float, int, int]:
    """How far ``controller/``'s field, in ball arithmetic, is from the kernel's.

    It is measured at states ``y = [u, qdot, theta_hat]`` in the gap coordinates, in units of the
    kernel's rounding bound.

    Both against the rescaled time (:data:`verification.fastpath.GAP`): the kernel's ``sigma
    [qddot, theta_hat_dot]`` with its bound (:func:`verification.fastpath._kernel.field_rounding` in
    the gap coordinates), ``controller/``'s by :func:`verification.simulation.rescaled_field`,
    whose radius is added to the bound. Returns the largest share, the states compared and
    those that could not be (deeper than the balls' precision allows, or a field undefined).
    """
    if not len(t):
        return 0.0, 0, 0
    from verification import simulation

    kernel, bound = _kernel_field(scenario, t, y, fastpath.GAP)
    worst, compared = 0.0, 0
    for k in range(len(t)):
        # Where sigma underflows the bound of theta_hat_dot's terms is not defined: the
        # components whose bound is are compared, and a state counts when qddot's are.
        usable = np.isfinite(kernel[k, 2:]) & np.isfinite(bound[k, 2:])
        if not usable[:2].all():
            continue
        true = simulation.rescaled_field(scenario, float(t[k]), y[k])
        if true is None:
            continue
        middle, radius = true
        excess = (np.abs(kernel[k, 2:] - middle) - radius)[usable]
        limit = bound[k, 2:][usable]
        with np.errstate(divide="ignore", invalid="ignore"):
            shares = np.where(excess > 0, excess / limit, 0.0)
        worst = max(worst, float(np.max(np.where(np.isnan(shares), math.inf, shares))))
        compared += 1
    return worst, compared, len(t) - compared


def _kernel_field(scenario: Scenario, t: Array, y: Array, coordinates: int) -> tuple[Array, Array]:
    """The kernel's field at ``(t, y)`` in ``coordinates`` and its rounding bound.

    The bound is that of :meth:`verification.fastpath.FastPath.field_rounding`.
    """
    return fast_path(scenario).field_rounding(
        np.ascontiguousarray(t, dtype=float), np.ascontiguousarray(y, dtype=float), coordinates
    )


def field_mismatch_at(
    scenario: Scenario, t: Array, y: Array, near: NDArray[np.bool_] | None = None
) -> tuple[float, int, int]:
    """How far ``controller/``'s field is from the kernel's, in rounding bounds.

    It is measured at states ``y = [q, qdot, theta_hat]`` and times ``t``.

    Returns the largest ``|f_controller - f_kernel|_i / bound_i``
    (:meth:`verification.fastpath.FastPath.field_rounding`), the number of states compared, and the
    number that could not be: those marked ``near`` the barrier (within reach of its rounding,
    :data:`NEAR_BARRIER`), and those where a field or a rounding bound is undefined. One
    implementation outside its domain where the other is not counts as an infinite mismatch.
    """
    if near is not None and near.any():
        share, compared, skipped = field_mismatch_at(scenario, t[~near], y[~near])
        return share, compared, skipped + int(near.sum())
    if not len(t):
        return 0.0, 0, 0
    kernel, bound = _kernel_field(scenario, t, y, fastpath.JOINT)
    with np.errstate(invalid="ignore", over="ignore", divide="ignore"):
        independent = vector_field(scenario, np.asarray(t, dtype=float), np.asarray(y, float))
    kernel_defined = np.all(np.isfinite(kernel), axis=1)
    independent_defined = np.all(np.isfinite(independent), axis=1)
    if np.any(kernel_defined != independent_defined):
        return math.inf, len(t), int(np.sum(~(kernel_defined & independent_defined)))
    both = kernel_defined & np.all(np.isfinite(bound), axis=1)
    if not both.any():
        return math.inf, 0, len(t)
    gap = np.abs(independent[both] - kernel[both])
    shares = np.where(gap > 0, gap / np.where(bound[both] > 0, bound[both], math.inf), 0.0)
    worst = float(np.max(np.where(bound[both] > 0, shares, np.where(gap > 0, math.inf, 0.0))))
    return worst, int(both.sum()), int(len(t) - both.sum())


def along_the_run(
    confirming: Trace, name: str, requirement: stl.Requirement | None = None
) -> Faithfulness:
    """The faithfulness question answered on the confirming run's own states.

    The answer is ``agrees``, or ``undecided`` with the reason (see :func:`check_faithful`).
    """
    share, compared, skipped, near = field_mismatch(confirming)
    method = "controller/ field and signals along the DOP853 re-check"
    if not share <= 1.0 or not compared:
        return Faithfulness(
            "undecided",
            method,
            f"the fields differ by {share:.3g} times their rounding bound "
            f"({compared} states compared, {near} of them near the barrier in ball arithmetic, "
            f"{skipped} not)",
        )
    judged = _judge(
        with_controller_signals(confirming), name, "controller signals", None, requirement
    )
    if judged.outcome not in ("confirmed", "unresolvable"):
        return Faithfulness(
            "undecided", method, f"controller/'s signals give {judged.outcome}: {judged.detail}"
        )
    return Faithfulness(
        "agrees",
        method,
        f"the fields agree within {share:.2g} of their rounding bound at {compared} states "
        f"({near} of them within {NEAR_BARRIER:g} of the barrier, in ball arithmetic; "
        f"{skipped} within reach of it not compared); controller/'s own signals: "
        f"{judged.outcome}, margin {judged.margin:.4g}",
    )
