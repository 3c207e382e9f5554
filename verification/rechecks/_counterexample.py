"""Counterexamples: confirm a violation with an independent integrator, and save it replayably.

A violation found on the fast path answers two questions, kept apart. *Is it a numerical
artifact?* It is re-simulated on the same compiled right-hand side at a tighter tolerance,
within a budget proportionate to the horizon, by scipy's DOP853 (:func:`confirm`); the outcome
is one of :data:`OUTCOMES`: ``confirmed`` when it is still violated, ``spurious`` (a numerical
artifact) when not, ``inconclusive`` when the re-check ended early, and, for ``barrier`` and
``constraint`` only, ``unresolvable`` when the re-check stopped at the barrier and neither
the field (:mod:`verification.properties.approach`) nor a growing energy shows it reaching it
(:func:`_at_the_barrier`). For a design with a
barrier the re-check integrates the gap coordinates, which carry the distance to the barrier
with full relative precision, against a time rescaled by ``1 - xi^2``
(:func:`verification.fastpath._kernel.rescaled`): an approach is followed however close it comes, a
bounce is integrated through, and a crossing is a finite-time blow-up. State properties are
re-checked with a different finite-difference step (:data:`STATE_RECHECK`). *Is the fast path
faithful?* A confirmed violation of a trace property is re-run on the independent
``controller/`` implementation (:func:`check_faithful`); if that does not violate it, the two
implementations disagree: a defect of the harness. Scenarios are written as JSON that
:func:`scenario_from_json` turns back into the identical scenario (floats round-trip exactly).
"""

from __future__ import annotations

import dataclasses
import json
import math
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from controller import (
    BreathingBox,
    Circle,
    EllipseConstraint,
    Gains,
    Lissajous,
    Robot,
    Scenario,
    StaticBox,
    law_named,
    vector_field,
)
from controller.designs import design_of
from verification import catalog, fastpath, properties
from verification.fastpath import fast_path
from verification.properties import Verdict, approach, stl
from verification.scenarios import SampledStates
from verification.simulation import Outcome, Trace, simulate, with_controller_signals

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

_SHAPES: dict[str, type] = {
    cls.__name__: cls for cls in (StaticBox, EllipseConstraint, BreathingBox, Circle, Lissajous)
}


def _plain(value: Any) -> Any:
    if isinstance(value, tuple | list):
        return [_plain(v) for v in value]
    return value


def scenario_to_json(scenario: Scenario) -> dict[str, Any]:
    """A JSON-ready description of a scenario; shapes carry their class name as ``type``."""
    out: dict[str, Any] = {}
    for f in dataclasses.fields(scenario):
        value = getattr(scenario, f.name)
        if dataclasses.is_dataclass(value) and not isinstance(value, type):
            entry = {g.name: _plain(getattr(value, g.name)) for g in dataclasses.fields(value)}
            if type(value).__name__ in _SHAPES:
                entry = {"type": type(value).__name__, **entry}
            out[f.name] = entry
        else:
            out[f.name] = _plain(value)
    return out


def scenario_from_json(data: dict[str, Any]) -> Scenario:
    """The scenario :func:`scenario_to_json` described, checked again.

    Raises
    ------
    ScenarioError
        If it breaks an assumption or a field has the wrong type or length (as any scenario).
    ValueError
        For an unknown shape type, a missing part or an unknown field.
    """
    if not isinstance(data, dict):
        raise ValueError(f"not a scenario description: a JSON object is expected, got {data!r}")
    fields = dict(data)
    try:
        for name in ("robot", "gains", "constraint", "reference"):
            if not isinstance(fields.get(name, {}), dict):
                raise ValueError(f"not a scenario description: {name!r} must be an object")
        for name in ("constraint", "reference"):
            if name in fields:
                entry = dict(fields[name])
                kind = entry.pop("type", None)
                if kind not in _SHAPES:
                    raise ValueError(
                        f"not a scenario description: unknown {name} type {kind!r}; "
                        f"known: {', '.join(_SHAPES)}"
                    )
                fields[name] = _SHAPES[kind](**_tuples(entry))
        for name, part in (("robot", Robot), ("gains", Gains)):
            if name in fields:
                fields[name] = part(**_tuples(fields[name]))
        return Scenario(**_tuples(fields))
    except TypeError as error:
        raise ValueError(f"not a scenario description: {error}") from error


def _tuples(entry: dict[str, Any]) -> dict[str, Any]:
    return {k: tuple(v) if isinstance(v, list) else v for k, v in entry.items()}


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
) -> tuple[Confirmation, Trace | None]:
    """Is the violation a numerical artifact? Re-check it; see the module docstring.

    Trace properties are re-simulated on the compiled right-hand side by DOP853 at
    :data:`CONFIRM_RTOL` (``on_step`` sees each accepted step); state properties are
    re-differenced with another step (:data:`STATE_RECHECK`). For a claim at every instant
    (:data:`catalog.INSTANT_PROPERTIES`) the re-check covers ``[0, until]`` first: a
    violation there is one of the whole run. Whatever it does not confirm is re-checked over
    the whole horizon. A re-check that did not get as far as the violation's time ``at`` (the
    fast path's) calls nothing ``spurious``: its outcome is ``inconclusive``.
    """
    if name in catalog.STATE_PROPERTIES:
        if states is None:
            raise ValueError(f"{name} needs the sampled states of the violation")
        method, verdict = properties.recheck_states(scenario, states, name)
        outcome = "confirmed" if verdict.violated else "spurious"
        return Confirmation(outcome, verdict.margin, verdict.time, method, verdict.detail), None
    if until is not None and name in catalog.INSTANT_PROPERTIES and until < scenario.horizon:
        prefix = confirming_trace(replace(scenario, horizon=until), on_step=on_step)
        found = _judge(prefix, name, f"compiled rhs, over [0, {until:.4g}] s")
        if found.outcome in ("confirmed", "unresolvable"):
            return found, prefix
    trace = confirming_trace(scenario, on_step=on_step)
    return _judge(trace, name, "compiled rhs", at), trace


def _judge(trace: Trace, name: str, rhs: str, at: float | None = None) -> Confirmation:
    """The re-check's outcome for trace property ``name`` on a confirming ``trace``; one that
    ended before ``at`` (the violation's time) shows no artifact."""
    verdict = properties.check_trace(trace, (name,))[name]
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
    """The violation's outcome: ``disagreement`` when the implementations disagree, else the
    artifact re-check's (:data:`OUTCOMES`)."""
    return "disagreement" if faithfulness.verdict == "disagrees" else confirmation.outcome


def check_faithful(
    scenario: Scenario,
    name: str,
    confirmation: Confirmation,
    confirming: Trace | None = None,
    *,
    independent: bool = False,
    on_step: Callable[[float], None] | None = None,
    states: SampledStates | None = None,
) -> Faithfulness:
    """Is the fast path faithful to ``controller/`` on a confirmed violation of ``name``?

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
        along = along_the_run(confirming, name)
        if along.verdict == "agrees":
            return along
    independent_run = _judge(
        confirming_trace(scenario, independent=True, on_step=on_step), name, "controller rhs"
    )
    if independent_run.outcome == "inconclusive":
        return Faithfulness("inconclusive", independent_run.method, independent_run.detail)
    agrees = independent_run.outcome in ("confirmed", "unresolvable")
    return Faithfulness(
        "agrees" if agrees else "disagrees",
        independent_run.method,
        f"{independent_run.outcome}: {independent_run.detail} "
        f"(margin {independent_run.margin:.4g})",
    )


def _fields_along(confirming: Trace | None, outcome: str) -> Faithfulness:
    """Faithfulness where the re-check did not confirm the violation (``unresolvable``,
    ``spurious``, ``inconclusive``): that outcome rests on the kernel's field along the
    re-check, near the barrier included, so the fields are compared there
    (:func:`field_mismatch`); ``disagrees`` is a defect of the harness."""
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
    """Up to ``most`` accepted states of a run within :data:`NEAR_BARRIER` of its barrier that
    it integrated in the gap coordinates, ``(t, [u, qdot, theta_hat])``: spread evenly over
    them, the deepest (largest ``|u|``) always among them."""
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
    """How far ``controller/``'s field, in ball arithmetic, is from the kernel's at states ``y
    = [u, qdot, theta_hat]`` in the gap coordinates, in units of the kernel's rounding bound.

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
    """The kernel's field at ``(t, y)`` in ``coordinates`` and its rounding bound
    (:meth:`verification.fastpath.FastPath.field_rounding`)."""
    return fast_path(scenario).field_rounding(
        np.ascontiguousarray(t, dtype=float), np.ascontiguousarray(y, dtype=float), coordinates
    )


def field_mismatch_at(
    scenario: Scenario, t: Array, y: Array, near: NDArray[np.bool_] | None = None
) -> tuple[float, int, int]:
    """How far ``controller/``'s field is from the kernel's at states ``y = [q, qdot,
    theta_hat]`` and times ``t``, in rounding bounds.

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


def along_the_run(confirming: Trace, name: str) -> Faithfulness:
    """The faithfulness question answered on the confirming run's own states (see
    :func:`check_faithful`): ``agrees``, or ``undecided`` with the reason."""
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
    judged = _judge(with_controller_signals(confirming), name, "controller signals")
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


def _at_the_barrier(trace: Trace, verdict: Verdict) -> tuple[str, str]:
    """The outcome of a violated ``barrier`` or ``constraint`` re-check, and what decided it.

    Decided on what the run showed, and nothing else. A run that did not stop at the barrier
    violated the bound at an accepted step (``confirmed``), and so did one with an accepted
    step past it before the stop. A stop at the barrier is a crossing when the field shows the
    solution reaching it (:func:`verification.properties.approach.decide`: the closing speed against
    the largest push back the field can give over the remaining distance), or when the run blew
    up into it: the energy ``V2`` or an estimate grew ``BLOW_UP_GROWTH``-fold over the last
    ``BLOW_UP_WINDOW`` of the run (:func:`_blew_up`). Anything else is ``unresolvable``: an
    approach deeper than the coordinates follow, whose push back grows without bound (so that
    it may turn), at an energy that allowed it; never excused by the theorem under test.
    """
    if trace.status.outcome is not Outcome.BARRIER_REACHED:
        return "confirmed", ""
    series = verdict.series
    if series is None or len(series) < 2 or float(np.min(series[:-1])) < 0:
        return "confirmed", ""
    found = approach.decide(trace)
    if found is not None and found.reaches:
        return "confirmed", f"the approach reaches the barrier: {found.detail}"
    if _blew_up(trace):
        return "confirmed", ""
    gap = float(np.min(trace.gap[-1]))
    field = f"; {found.detail}" if found is not None else ""
    return "unresolvable", (
        f"unresolvable: the re-check stopped at t = {trace.status.time:.6g} s, 1 - |xi| = "
        f"{gap:.3g} ({trace.status.reason}), with neither the energy V2 nor an estimate growing "
        f"{BLOW_UP_GROWTH:g}-fold in its last {BLOW_UP_WINDOW:.0%}{field}: neither a crossing "
        "nor an artifact is shown"
    )


#: The kinds of violation a counterexample reports, and what each means.
KINDS = {
    "at the initial condition": "violated at t = 0: the start itself, not the closed loop",
    "negative robustness": "an STL requirement's robustness at t = 0 is negative: the run, as "
    "its accepted steps sample it, does not satisfy the formula",
    "crossed": "an accepted step of the run lies past the bound",
    "reaches the barrier": "the run stopped at the barrier closing on it faster than the "
    "field can push back over the remaining distance: the solution reaches it in finite time",
    "finite-time blow-up": "the run stopped at the violation while its energy V2 or the "
    "estimates grew without bound",
    "reached within round-off": "the run stopped at the bound, within round-off of it, with no "
    "signal growing: the integrator could not take a smaller step that stays inside",
}

#: A signal that grew this many times over the last ``BLOW_UP_WINDOW`` of a run is blowing up.
BLOW_UP_GROWTH, BLOW_UP_WINDOW = 10.0, 0.01


def _growth(trace: Trace) -> list[tuple[str, float, float]]:
    """Signals that grew ``BLOW_UP_GROWTH``-fold over the last ``BLOW_UP_WINDOW`` of the run:
    ``(name, at the window's start, at the end)``, the energy ``V2`` and the estimates
    ``theta_hat`` first (:data:`ENERGY_SIGNALS`), then the largest growth first."""
    t = np.asarray(trace.t)
    start = int(np.searchsorted(t, t[-1] * (1.0 - BLOW_UP_WINDOW)))
    if start >= len(t) - 1:
        return []
    found = []
    signals = (
        *(("V2", ""), ("theta_hat", "kg"), ("u", "gap coordinate")),
        *(("tau", "N m"), ("qdot", "rad/s"), ("g", "")),
    )
    for name, unit in signals:
        values = np.abs(np.asarray(getattr(trace, name)))
        for i in (0, 1) if values.ndim == 2 else (None,):
            column = values if i is None else values[:, i]
            before, after = float(column[start]), float(column[-1])
            if after > BLOW_UP_GROWTH * max(before, 1e-12):
                label = name if i is None else f"{name}_{i + 1}"
                found.append((label + (f" [{unit}]" if unit else ""), before, after))
    return sorted(
        found,
        key=lambda item: (not item[0].startswith(ENERGY_SIGNALS), -item[2] / max(item[1], 1e-12)),
    )


#: The signals whose growth makes a stop at the barrier a finite-time blow-up: the energy and
#: the estimates, which are no function of the distance to the barrier. The coupling ``g``,
#: ``tau`` and ``qdot`` grow at every close approach, a bounce included.
ENERGY_SIGNALS = ("V2", "theta_hat")


def _blew_up(trace: Trace) -> bool:
    """Whether an energy signal (:data:`ENERGY_SIGNALS`) grew ``BLOW_UP_GROWTH``-fold over
    the last ``BLOW_UP_WINDOW`` of the run."""
    return any(name.startswith(ENERGY_SIGNALS) for name, _, _ in _growth(trace))


def violation_kind(trace: Trace | None, verdict: Verdict, outcome: str) -> tuple[str, str]:
    """What happened at a violation of a trace property: a key of :data:`KINDS` and a sentence.

    Read on the run that is shown (the re-check's when there is one). A state property has no
    run: ``("", ...)``. An ``unresolvable`` approach, where nothing grew, is never called a
    blow-up.
    """
    if trace is None:
        return "", "violated at sampled states of the vector field, not along a run"
    if not verdict.violated:
        return "", (
            f"the re-check does not show the violation ({outcome}; {verdict.name} "
            f"{verdict.status}, margin {verdict.margin:.3g}): nothing to say what the run did"
        )
    t = np.asarray(trace.t)
    when = verdict.time
    if verdict.name in stl.REGISTERED:
        formula = stl.REGISTERED[verdict.name].formula
        least = f"; its robustness is decided at t = {when:.6g} s" if when > t[0] else ""
        return "negative robustness", (
            f"the robustness of {formula} at t = 0 is {verdict.margin:.3g} < 0{least}"
        )
    if math.isfinite(when) and when <= t[0]:
        return "at the initial condition", (
            f"{verdict.name} is violated by the start itself (margin {verdict.margin:.3g}): "
            "the closed loop has not acted yet"
        )
    at_stop = not trace.status.completed and math.isfinite(when) and when >= t[-1]
    if not at_stop:
        return "crossed", (
            f"an accepted step at t = {when:.6g} s lies past the bound by {-verdict.margin:.3g} "
            f"({verdict.detail})"
        )
    found = approach.decide(trace) if outcome != "unresolvable" else None
    if found is not None and found.reaches:
        return "reaches the barrier", (
            f"the run stopped at t = {when:.6g} s at the bound, closing on it: {found.detail}"
        )
    grown = _growth(trace) if outcome != "unresolvable" and _blew_up(trace) else []
    if grown:
        listed = ", ".join(f"{n} {a:.3g} -> {b:.3g}" for n, a, b in grown[:4])
        return "finite-time blow-up", (
            f"the run stopped at t = {when:.6g} s at the bound; over its last "
            f"{BLOW_UP_WINDOW:.0%} {listed}"
        )
    why = (
        "the run came closer than its coordinates can follow, and neither a crossing nor an "
        "artifact is shown"
        if outcome == "unresolvable"
        else "every smaller step left the domain, so the stop is the violation"
    )
    return "reached within round-off", (
        f"the run stopped at t = {when:.6g} s with margin {verdict.margin:.3g}, within round-off "
        f"of the bound, with neither the energy V2 nor an estimate growing "
        f"{BLOW_UP_GROWTH:g}-fold in its last {BLOW_UP_WINDOW:.0%}: {why}"
    )


def counterexample_json(
    name: str,
    scenario: Scenario,
    verdict: Verdict,
    confirmation: Confirmation,
    faithfulness: Faithfulness,
    states: SampledStates | None,
    recording: str | None,
    kind: str = "",
    what_happened: str = "",
) -> bytes:
    """The replayable JSON record of a counterexample.

    ``recording`` is the recording's file name, relative to the JSON file's own folder;
    ``kind`` and ``what_happened`` come from :func:`violation_kind`.
    """
    record: dict[str, Any] = {
        "property": name,
        "claim": catalog.CLAIMS[name],
        **(
            {"requirement": dataclasses.asdict(stl.REGISTERED[name])}
            if name in stl.REGISTERED
            else {}
        ),
        "scenario": scenario_to_json(scenario),
        "margin": verdict.margin,
        "time": verdict.time,
        "detail": verdict.detail,
        "kind": kind,
        "what_happened": what_happened,
        "confirmed": outcome_of(confirmation, faithfulness) == "confirmed",
        "outcome": outcome_of(confirmation, faithfulness),
        "confirmation": dataclasses.asdict(confirmation),
        "faithfulness": dataclasses.asdict(faithfulness),
        "recording": recording,
    }
    if states is not None:
        record["states"] = {"t": states.t.tolist(), "y": states.y.tolist()}
    return (json.dumps(record, indent=2, allow_nan=True) + "\n").encode()


class CounterexampleError(ValueError):
    """A counterexample file that cannot be replayed: the message names the file and the
    field at fault."""


def load(path: Path) -> tuple[dict[str, Any], Scenario, SampledStates | None]:
    """A counterexample JSON file, checked field by field: its record, its scenario (checked
    again, as any scenario) and, for a state property, its sampled states. An STL
    requirement's counterexample registers its requirement in this process.

    Raises
    ------
    CounterexampleError
        Naming the file and what is wrong with it, before anything is simulated.
    """
    try:
        record = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as error:
        raise CounterexampleError(f"cannot read {path}: {error}") from error
    if not isinstance(record, dict):
        raise CounterexampleError(f"{path} is not a counterexample: a JSON object is expected")
    name = record.get("property")
    given = record.get("requirement")
    if isinstance(given, dict) and name not in catalog.PROPERTIES:
        fields = {key: given.get(key) for key in ("name", "formula", "source", "claim")}
        if fields["name"] != name or not all(isinstance(v, str) for v in fields.values()):
            raise CounterexampleError(
                f"{path}: 'requirement' must give the name, formula and source"
            )
        stl.register([stl.Requirement(**fields)])  # type: ignore[arg-type]
    elif name not in catalog.PROPERTIES:
        raise CounterexampleError(
            f"{path}: 'property' must be one of {', '.join(catalog.PROPERTIES)}, got {name!r}"
        )
    if not isinstance(record.get("scenario"), dict):
        raise CounterexampleError(f"{path}: 'scenario' must be a JSON object")
    try:
        scenario = scenario_from_json(record["scenario"])
    except ValueError as error:
        raise CounterexampleError(f"{path}: {error}") from error
    states = None
    if name in catalog.STATE_PROPERTIES:
        raw = record.get("states")
        try:
            t = np.asarray(raw["t"], dtype=np.float64)  # type: ignore[index]
            y = np.asarray(raw["y"], dtype=np.float64)  # type: ignore[index]
        except (KeyError, TypeError, ValueError) as error:
            raise CounterexampleError(
                f"{path}: {name} needs 'states' with 't' and 'y': {error}"
            ) from error
        if t.ndim != 1 or y.shape != (t.size, 6) or not t.size:
            raise CounterexampleError(
                f"{path}: 'states' must hold n times and n states of 6 values, got shapes "
                f"{t.shape} and {y.shape}"
            )
        if not (np.all(np.isfinite(t)) and np.all(np.isfinite(y))):
            raise CounterexampleError(f"{path}: 'states' holds non-finite values")
        states = SampledStates(t, y)
    return record, scenario, states


@dataclass(frozen=True)
class Replayed:
    """A counterexample run again as the search ran it: the fast path's verdict on its
    property, and the artifact re-check's (over the same prefix first, then the horizon)."""

    record: dict[str, Any]
    name: str
    scenario: Scenario
    states: SampledStates | None
    verdict: Verdict
    confirmation: Confirmation
    confirming: Trace | None


def replay(path: Path, design: str | None = None) -> Replayed:
    """Run the counterexample in ``path`` again (under ``design`` instead of its own, if
    given): the one implementation behind the ``replay`` command and the claims' evidence.

    Raises
    ------
    CounterexampleError
        For a file :func:`load` refuses.
    """
    record, scenario, states = load(path)
    if design is not None:
        scenario = scenario.replace(design=design)
    name = record["property"]
    if states is not None:
        verdict = properties.check_states(scenario, states, (name,))[name]
        until = None
    else:
        verdict = properties.check_trace(simulate(scenario), (name,))[name]
        until = 2.0 * verdict.time + PREFIX_SLACK if math.isfinite(verdict.time) else None
    confirmation, confirming = confirm(scenario, name, states, until=until, at=verdict.time)
    return Replayed(record, name, scenario, states, verdict, confirmation, confirming)
