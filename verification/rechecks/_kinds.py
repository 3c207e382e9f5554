"""What a confirmed run did at its violation (:data:`KINDS`), in a word and a sentence.

The kinds are: crossed, reached the barrier, blew up, violated at the start, negative robustness.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from verification.properties import Verdict, approach, stl
from verification.simulation import Outcome, Trace

Array = NDArray[np.float64]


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
    """Signals that grew ``BLOW_UP_GROWTH``-fold over the last ``BLOW_UP_WINDOW`` of the run.

    Each is ``(name, at the window's start, at the end)``, signed as the signal is (the growth
    is of its magnitude); the energy ``V2`` and the estimates ``theta_hat`` come first
    (:data:`ENERGY_SIGNALS`), then the largest growth first.
    """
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
        values = np.asarray(getattr(trace, name))
        for i in (0, 1) if values.ndim == 2 else (None,):
            column = values if i is None else values[:, i]
            before, after = float(column[start]), float(column[-1])
            if abs(after) > BLOW_UP_GROWTH * max(abs(before), 1e-12):
                label = name if i is None else f"{name}_{i + 1}"
                found.append((label + (f" [{unit}]" if unit else ""), before, after))
    return sorted(
        found,
        key=lambda item: (
            not item[0].startswith(ENERGY_SIGNALS),
            -abs(item[2]) / max(abs(item[1]), 1e-12),
        ),
    )


#: The signals whose growth makes a stop at the barrier a finite-time blow-up: the energy and
#: the estimates, which are no function of the distance to the barrier. The coupling ``g``,
#: ``tau`` and ``qdot`` grow at every close approach, a bounce included.
ENERGY_SIGNALS = ("V2", "theta_hat")


def _blew_up(trace: Trace) -> bool:
    """Whether an energy signal grew ``BLOW_UP_GROWTH``-fold over the last ``BLOW_UP_WINDOW``.

    The energy signals are :data:`ENERGY_SIGNALS`, and the window is the last of the run.
    """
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
    if verdict.requirement is not None:
        formula = verdict.requirement.formula
        first = stl.first_violated(verdict.requirement, stl.signals_of(trace))
        crossed = "" if first is None else f", first violated at t = {first:.6g} s"
        decided = when > t[0] and when != first
        least = f"; its robustness is decided at t = {when:.6g} s" if decided else ""
        return "negative robustness", (
            f"the robustness of {formula} at t = 0 is {verdict.margin:.3g} < 0{crossed}{least}"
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
