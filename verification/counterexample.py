"""Counterexamples: confirm a violation with an independent integrator, and save it replayably.

A violation found on the fast path answers two questions, kept apart. *Is it a numerical
artifact?* It is re-simulated on the same compiled right-hand side at a tighter tolerance,
within a budget proportionate to the horizon, by scipy's DOP853 (:func:`confirm`); the outcome
is one of :data:`OUTCOMES`: ``confirmed`` when it is still violated, ``spurious`` (a numerical
artifact) when not, ``inconclusive`` when the re-check ended early, and, for ``barrier`` and
``constraint`` only, ``unresolvable`` when the re-check stopped at the barrier while the proof's
premise still held. State properties are re-checked with a different finite-difference step
(:data:`STATE_RECHECK`). *Is the fast path faithful?* A confirmed violation of a trace property
is re-run on the independent ``controller/`` implementation (:func:`check_faithful`); if that
does not violate it, the two implementations disagree: a defect of the harness. Scenarios are
written as JSON that :func:`scenario_from_json` turns back into the identical scenario (floats
round-trip exactly).
"""

from __future__ import annotations

import dataclasses
import json
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from controller import (
    LAWS,
    BreathingBox,
    Circle,
    EllipseConstraint,
    Gains,
    Lissajous,
    Robot,
    Scenario,
    StaticBox,
)
from verification import properties
from verification._catalog import OUTCOMES as OUTCOMES
from verification.properties import SampledStates, Verdict
from verification.simulation import Outcome, Trace, simulate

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
    return LAWS[scenario.law].mutation != 0


def confirming_trace(
    scenario: Scenario,
    *,
    independent: bool = False,
    on_step: Callable[[float], None] | None = None,
) -> Trace:
    """The scenario under scipy's DOP853 at the confirming tolerances and budget.

    By default on the fast path's compiled right-hand side (the artifact question: the same
    equations under an independent, tighter integrator); with ``independent``, on the
    ``controller/`` implementation (the faithfulness question).
    """
    budget = max(CONFIRM_FLOOR, int(CONFIRM_EVALUATIONS_PER_SECOND * scenario.horizon))
    return simulate(
        scenario,
        method="DOP853",
        rtol=CONFIRM_RTOL,
        atol=CONFIRM_ATOL,
        max_steps=budget,
        compiled_rhs=not independent,
        on_step=on_step,
    )


#: How the state properties are re-checked: with a different finite-difference step, so that
#: an artifact of rounding (which scales like 1/step) or of truncation (like step^2) changes
#: while a real defect does not. ``alpha_c1``: offsets 100 times larger (rounding 100 times
#: smaller; the cubic term's share of the slope, 3 kz eps^2, stays below 1e-6 of it).
#: ``proof_steps``: a step 10 times larger (rounding allowance 10 times smaller; the
#: truncation error is estimated by the differences themselves).
STATE_RECHECK = {"alpha_c1": ("offset", 1e-4), "proof_steps": ("step", properties.FD_STEP * 10)}


def confirm(
    scenario: Scenario,
    name: str,
    states: SampledStates | None = None,
    on_step: Callable[[float], None] | None = None,
) -> tuple[Confirmation, Trace | None]:
    """Is the violation a numerical artifact? Re-check it; see the module docstring.

    Trace properties are re-simulated on the compiled right-hand side by DOP853 at
    :data:`CONFIRM_RTOL` (``on_step`` sees each accepted step); state properties are
    re-differenced with another step (:data:`STATE_RECHECK`).
    """
    if name in properties.STATE_PROPERTIES:
        if states is None:
            raise ValueError(f"{name} needs the sampled states of the violation")
        what, value = STATE_RECHECK[name]
        if name == "alpha_c1":
            verdict = properties.alpha_c1(scenario, states, offset=value)
        else:
            verdict = properties.proof_steps(scenario, states, step=value)
        method = f"finite differences, {what} {value:g}"
        outcome = "confirmed" if verdict.violated else "spurious"
        return Confirmation(outcome, verdict.margin, verdict.time, method, verdict.detail), None
    trace = confirming_trace(scenario, on_step=on_step)
    return _judge(trace, name, "compiled rhs"), trace


def _judge(trace: Trace, name: str, rhs: str) -> Confirmation:
    """The re-check's outcome for trace property ``name`` on a confirming ``trace``."""
    verdict = properties.check_trace(trace, (name,))[name]
    method = f"DOP853 rtol={CONFIRM_RTOL:g} ({rhs})"
    if verdict.status == "inconclusive":
        outcome, detail = "inconclusive", f"{verdict.detail}; the re-check ended: {trace.status}"
    elif not verdict.violated:
        outcome = "spurious"
        detail = (
            f"{verdict.detail}: not violated at rtol {CONFIRM_RTOL:g} (margin {verdict.margin:.4g})"
        )
    else:
        outcome, detail = "confirmed", verdict.detail
        if name in ("barrier", "constraint"):
            why = _unresolvable(trace, verdict)
            if why:
                outcome, detail = "unresolvable", f"{detail}; {why}"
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
    on_step: Callable[[float], None] | None = None,
) -> Faithfulness:
    """Re-run a confirmed violation of trace property ``name`` on the ``controller/`` path."""
    if not confirmation.confirmed:
        return Faithfulness("not checked", "", f"the violation was {confirmation.outcome}")
    if name in properties.STATE_PROPERTIES:
        return Faithfulness(
            "not checked", "", "state properties read the compiled kernel's signals only"
        )
    if _mutant(scenario):
        return Faithfulness(
            "not checked", "", f"{scenario.law} is planted in the fast path only, on purpose"
        )
    independent = _judge(
        confirming_trace(scenario, independent=True, on_step=on_step), name, "controller rhs"
    )
    if independent.outcome == "inconclusive":
        return Faithfulness("inconclusive", independent.method, independent.detail)
    agrees = independent.outcome in ("confirmed", "unresolvable")
    return Faithfulness(
        "agrees" if agrees else "disagrees",
        independent.method,
        f"{independent.outcome}: {independent.detail} (margin {independent.margin:.4g})",
    )


def _unresolvable(trace: Trace, verdict: Verdict) -> str:
    """Why a run that stopped at the barrier shows neither a crossing nor an artifact, or ``""``.

    Only when no accepted step is past the bound (the violation is the stop alone) and the
    proof's premise held up to the stop: every part of ``V2`` stayed below ``V2(0)`` plus the
    run's accumulated error allowance (the ``bounded`` property). The proof then still
    guarantees ``1 - xi^2 >= exp(-2 V2(0))``, so the exact solution has not reached the barrier,
    yet the integrator could not follow it (the coupling ``g`` grows like ``1 / (1 - |xi|)``).
    If ``V2`` rose, the premise broke and the approach is a confirmed violation.
    """
    if trace.status.outcome is not Outcome.BARRIER_REACHED:
        return ""
    series = verdict.series
    if series is None or len(series) < 2 or float(np.min(series[:-1])) < 0:
        return ""
    premise = properties.bounded(trace)
    if premise.violated:
        return ""
    gap = 1.0 - float(np.max(np.abs(trace.xi[-1])))
    floor = math.exp(-2.0 * float(trace.V2[0]))
    return (
        f"unresolvable: the re-check stopped at t = {trace.status.time:.6g} s with "
        f"1 - |xi| = {gap:.2e}; V2 never rose above V2(0) = {float(trace.V2[0]):.4g} beyond "
        f"its error allowance (bounded margin {premise.margin:.3g}), so the proof still "
        f"guarantees 1 - xi^2 >= {floor:.2e}: the integrator, not the solution, stopped"
    )


def counterexample_json(
    name: str,
    scenario: Scenario,
    verdict: Verdict,
    confirmation: Confirmation,
    faithfulness: Faithfulness,
    states: SampledStates | None,
    recording: str | None,
) -> bytes:
    """The replayable JSON record of a counterexample.

    ``recording`` is the recording's file name, relative to the JSON file's own folder.
    """
    record: dict[str, Any] = {
        "property": name,
        "claim": properties.CLAIMS[name],
        "scenario": scenario_to_json(scenario),
        "margin": verdict.margin,
        "time": verdict.time,
        "detail": verdict.detail,
        "confirmed": outcome_of(confirmation, faithfulness) == "confirmed",
        "outcome": outcome_of(confirmation, faithfulness),
        "confirmation": dataclasses.asdict(confirmation),
        "faithfulness": dataclasses.asdict(faithfulness),
        "recording": recording,
    }
    if states is not None:
        record["states"] = {"t": states.t.tolist(), "y": states.y.tolist()}
    return (json.dumps(record, indent=2, allow_nan=True) + "\n").encode()
