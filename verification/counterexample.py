"""Counterexamples: confirm a violation with an independent integrator, and save it replayably.

A violation found on the fast path is re-simulated at a tighter tolerance by ``solve_ivp``
(DOP853) on the reference path (``controller/``; the compiled right-hand side for mutants, which
exist only there) and re-checked: ``confirmed`` when it is still violated, ``spurious`` (a
numerical artifact) otherwise. A run that stops at the barrier is also spurious when the proof
itself lets the solution come closer to it than double precision resolves (large ``V2(0)``)
while ``V2`` never increased. State properties are re-checked with a finite-difference step ten
times smaller. Scenarios are written as JSON that :func:`scenario_from_json` turns back into the
identical scenario (floats round-trip exactly).
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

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
from verification.properties import SampledStates, Verdict
from verification.simulation import Trace, simulate

#: Tolerances of the confirming run.
CONFIRM_RTOL, CONFIRM_ATOL = 1e-10, 1e-12

#: Smallest ``1 - |xi|`` a double-precision run can tell from 0 at the barrier.
RESOLUTION = 1e-12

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


def _tuples(entry: dict[str, Any]) -> dict[str, Any]:
    return {k: tuple(v) if isinstance(v, list) else v for k, v in entry.items()}


def scenario_from_json(data: dict[str, Any]) -> Scenario:
    """The scenario :func:`scenario_to_json` described, checked again.

    Raises
    ------
    ScenarioError
        If it breaks an assumption (as any scenario would).
    ValueError
        For an unknown shape type or a malformed description.
    """
    fields = dict(data)
    try:
        for name in ("constraint", "reference"):
            entry = dict(fields[name])
            shape = _SHAPES[entry.pop("type")]
            fields[name] = shape(**_tuples(entry))
        fields["robot"] = Robot(**_tuples(fields["robot"]))
        fields["gains"] = Gains(**_tuples(fields["gains"]))
    except (KeyError, TypeError) as error:
        raise ValueError(f"not a scenario description: {error}") from error
    return Scenario(**_tuples(fields))


def write_atomic(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file in the same folder, then rename."""
    path.parent.mkdir(parents=True, exist_ok=True)
    handle, temporary = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    try:
        with os.fdopen(handle, "wb") as stream:
            stream.write(data)
        os.replace(temporary, path)
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise


@dataclass(frozen=True)
class Confirmation:
    """The re-check of a violation: still violated (``confirmed``) or a numerical artifact."""

    confirmed: bool
    margin: float
    time: float
    method: str
    detail: str


def _mutant(scenario: Scenario) -> bool:
    return LAWS[scenario.law].mutation != 0


def confirming_trace(scenario: Scenario) -> Trace:
    """The scenario on the reference path at the confirming tolerances."""
    return simulate(
        scenario,
        method="DOP853",
        rtol=CONFIRM_RTOL,
        atol=CONFIRM_ATOL,
        max_steps=20_000_000,
        compiled_rhs=_mutant(scenario),
    )


def confirm(
    scenario: Scenario, name: str, states: SampledStates | None = None
) -> tuple[Confirmation, Trace | None]:
    """Re-check property ``name`` on ``scenario`` independently; see the module docstring."""
    if name in properties.STATE_PROPERTIES:
        if states is None:
            raise ValueError(f"{name} needs the sampled states of the violation")
        step = properties.FD_STEP / 10
        verdict = properties.check_states(scenario, states, (name,), step)[name]
        method = f"finite-difference step {step:g} s"
        return Confirmation(
            verdict.violated, verdict.margin, verdict.time, method, verdict.detail
        ), None
    trace = confirming_trace(scenario)
    verdict = properties.check_trace(trace, (name,))[name]
    rhs = "compiled" if _mutant(scenario) else "controller"
    method = f"DOP853 rtol={CONFIRM_RTOL:g} ({rhs} rhs)"
    confirmed, detail = verdict.violated, verdict.detail
    if confirmed and "barrier reached" in f"{trace.status} {verdict.detail}":
        unresolvable = _unresolvable(trace)
        if unresolvable:
            confirmed, detail = False, f"{detail}; {unresolvable}"
    return Confirmation(confirmed, verdict.margin, verdict.time, method, detail), trace


def _unresolvable(trace: Trace) -> str:
    """Why reaching the barrier is no evidence against the theorem, or ``""`` if it is.

    The proof gives ``V1(t) <= V2(0)`` while ``V2`` does not increase, hence only
    ``1 - xi^2 >= exp(-2 V2(0))``. When that bound lies below :data:`RESOLUTION`, the exact
    solution may legitimately come closer to the barrier than a double-precision integrator
    can follow (the coupling ``g`` grows like ``1 / (1 - xi)``); a run that stops there while
    ``V2`` has not increased shows a limit of the arithmetic, not of the theorem.
    """
    gap = math.exp(-2.0 * float(trace.V2[0]))
    lyapunov = properties.check_trace(trace, ("lyapunov",))["lyapunov"]
    if gap >= RESOLUTION or lyapunov.violated:
        return ""
    return (
        f"spurious: V2(0) = {float(trace.V2[0]):.4g} allows 1 - xi^2 down to {gap:.1e}, "
        f"closer to the barrier than double precision follows, and V2 never increased"
    )


def counterexample_json(
    name: str,
    scenario: Scenario,
    verdict: Verdict,
    confirmation: Confirmation,
    states: SampledStates | None,
    recording: Path | None,
) -> bytes:
    """The replayable JSON record of a counterexample."""
    record: dict[str, Any] = {
        "property": name,
        "claim": properties.CLAIMS[name],
        "scenario": scenario_to_json(scenario),
        "margin": verdict.margin,
        "time": verdict.time,
        "detail": verdict.detail,
        "confirmed": confirmation.confirmed,
        "confirmation": dataclasses.asdict(confirmation),
        "recording": str(recording) if recording else None,
    }
    if states is not None:
        record["states"] = {"t": states.t.tolist(), "y": states.y.tolist()}
    return (json.dumps(record, indent=2, allow_nan=True) + "\n").encode()
