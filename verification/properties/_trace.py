"""Trace properties: the claims of Theorem 1 on one simulated run, with a margin at every step.

Their tolerances are named in :mod:`verification.properties._tolerances`.
Derivation: docs/explanation/tolerances.md.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Iterable

import numpy as np
from numpy.typing import NDArray

from controller import Scenario
from controller.designs import design_of
from verification.catalog import TRACE_PROPERTIES
from verification.fastpath import fast_path
from verification.properties import stl
from verification.properties._tolerances import ROUNDING, SAFETY, position_size
from verification.properties._verdict import Verdict, _dispatch, _verdict, not_applicable
from verification.simulation import Outcome, Trace

Array = NDArray[np.float64]


def _reached(trace: Trace, series: Array, gap: float) -> Array:
    """The margins, with the last one made negative when the run stopped at the barrier."""
    if trace.status.outcome is Outcome.BARRIER_REACHED:
        series[-1] = -max(gap, 1e-300)
    return series


def barrier(trace: Trace) -> Verdict:
    """Theorem 1 (i): ``1 - max_i |xi_i|`` at every step; negative if the run hit the barrier.

    No tolerance: the theorem allows ``|xi|`` arbitrarily close to 1 when ``V2(0)`` is large
    (``V1 <= V2(0)`` only gives ``xi^2 <= 1 - exp(-2 V2(0))``), so only a step at or past the
    barrier, or a run that cannot go on because every smaller step crosses it, violates it.
    ``not applicable`` on a design without a barrier.
    """
    design = design_of(trace.scenario)
    if "barrier" in design.not_applicable:
        return not_applicable("barrier", design)
    series = np.min(trace.gap, axis=1)  # 1 - max|xi|, exact on a run in the gap coordinates
    series = _reached(trace, series, float(series[-1]))
    return _verdict("barrier", series, trace.t, "1 - max|xi|", _ended_early(trace))


def constraint(trace: Trace) -> Verdict:
    """Theorem 1 (ii): ``min_i (kc_i - |x_i|)`` in m; negative if the run hit the barrier.

    Only where the design's barrier is the constraint itself (the paper's): a design whose
    barrier lies inside it (``constant-barrier``, up to ``K_i`` inside) stops at its barrier
    before ``kc``, so such a stop is ``inconclusive`` for the constraint, unless a step before
    it left the region.
    """
    series = np.min(trace.room, axis=1)  # kc - |x|, exact on a run in the gap coordinates
    detail = "min(kc - |x|) [m]"
    if design_of(trace.scenario).barrier_is_constraint:
        series = _reached(trace, series, float(series[-1]))
    elif trace.status.outcome is Outcome.BARRIER_REACHED:
        detail += f"; the run stopped at the design's barrier, {float(series[-1]):.3g} m inside kc"
    return _verdict("constraint", series, trace.t, detail, _ended_early(trace))


def region(trace: Trace) -> Verdict:
    """A run that starts inside the stated region stays in it: its margin in m at every step.

    Condition (33) admits starts outside the stated region (for (41), the corners of the box
    ``|x_i| < kc_i(0)`` outside the ellipse: :func:`admissible_outside_region` measures them).
    Such a run says nothing about the closed loop: it is ``inconclusive``, with that reason, and
    its margin is the start's distance outside (so the search steers back inside), so that the
    search keeps looking for a run that the dynamics carry out of the region.
    """
    series = np.asarray(trace.scenario.constraint.region_margin(trace.x, trace.t))
    if series[0] <= 0:
        return Verdict(
            "region",
            "inconclusive",
            float(-series[0]),
            float(trace.t[0]),
            f"the start lies {-series[0]:.3g} m outside the stated region, which condition (33) "
            "admits: only runs that start inside can show the dynamics leaving it",
        )
    return _verdict("region", series, trace.t, "margin to the region [m]", _ended_early(trace))


def admissible_outside_region(scenario: Scenario, grid: int = 801) -> tuple[float, float]:
    """Areas in m^2 of the starts (33) admits, ``|x_i| < kc_i(0)``, and of those outside it.

    Counted on a ``grid x grid`` lattice of cell centres over the box, so each area is exact to
    the lattice's resolution (the boundary cells, ``~2 grid`` of ``grid^2``, bound the error).
    """
    kc = scenario.signals_at(np.array([0.0]))[1].kc[0]
    u = (np.arange(grid) + 0.5) / grid * 2.0 - 1.0
    x1, x2 = np.meshgrid(u * kc[0], u * kc[1])
    points = np.column_stack((x1.ravel(), x2.ravel()))
    outside = scenario.constraint.region_margin(points, 0.0) <= 0
    box = 4.0 * float(kc[0] * kc[1])
    return box, box * float(np.mean(outside))


def _ended_early(trace: Trace) -> bool:
    """Whether the run ended before the horizon (or covers only a prefix of it).

    A claim over ``[0, T]`` cannot hold on such a run.

    (``barrier`` and ``constraint`` are violated by a stop at the barrier; every other property
    is inconclusive on such a run unless a step before the stop violates it.)
    """
    return not trace.covers_horizon


def v2_rounding(trace: Trace) -> Array:
    """The rounding error of ``V2`` at every step, propagated through the subtractions.

    Each part of ``V2`` is formed from a difference whose inputs carry ``ROUNDING`` of their
    size: ``z = x - xd`` in ``V1`` (``dV1/dz_i ~ |z_i| / k_i^2``, :func:`position_size`),
    ``v = xdot - alpha`` in the kinetic part (``|Mx v| <= |Mx|_F |v|``), ``theta_tilde =
    theta_hat - theta`` in the adaptive part (``|theta_tilde_i| / Gamma_i``); plus
    ``ROUNDING |V2|`` for the sums and logs.
    Near ``z = 0``, ``v = 0`` or ``theta_hat = theta`` the differences, not ``|V2|``, dominate.
    """
    scenario = trace.scenario
    k = np.minimum(trace.ka, trace.kb)
    size = position_size(scenario, trace.xd)
    barrier = np.sum(np.abs(trace.z) / k**2 * size, axis=1)
    inertia = np.linalg.norm(scenario.robot.task_inertia(trace.q), axis=(-2, -1))
    speed = np.sum(np.abs(trace.xdot) + np.abs(trace.alpha), axis=1)
    kinetic = inertia * np.linalg.norm(trace.v, axis=1) * speed
    theta = scenario.robot.theta
    tilde = trace.theta_hat - theta
    gamma = np.asarray(scenario.gains.Gamma)
    adaptive = np.sum(np.abs(tilde) / gamma * (np.abs(trace.theta_hat) + theta), axis=1)
    out: Array = ROUNDING * (np.abs(trace.V2) + barrier + kinetic + adaptive)
    return out


def _step_tolerance(trace: Trace) -> Array:
    """The error of each step's change of ``V2``: its local error's effect, and rounding.

    ``SAFETY`` times the local error's effect on ``V2`` (``nan`` where undefined), plus twice
    :func:`v2_rounding`: both ends of a difference of ``V2`` carry its rounding.
    """
    in_gap = np.isfinite(trace.u[:, 0])
    position = np.where(in_gap[:, None], trace.u, trace.q)
    y = np.ascontiguousarray(np.column_stack((position, trace.qdot, trace.theta_hat)))
    tol = fast_path(trace.scenario).v2_step_tolerance(
        np.ascontiguousarray(trace.t),
        y,
        np.ascontiguousarray(trace.local_error),
        in_gap,
    )
    out: Array = SAFETY * np.asarray(tol) + 2.0 * v2_rounding(trace)
    return out


def _dissipation(trace: Trace) -> Array:
    """``rho + v^T Kv v`` of (32) at every step, ``rho`` the design's.

    For a log barrier ``rho`` is ``sum kappa_z xi^4 / (1 - xi^2)``, with ``1 - xi^2`` from the run's
    exact ``1 - |xi|``.
    """
    kz, kv = np.asarray(trace.scenario.gains.Kz), np.asarray(trace.scenario.gains.Kv)
    rho = np.sum(design_of(trace.scenario).dissipation(trace.xi, kz, trace.gap), axis=1)
    out: Array = rho + np.sum(kv * trace.v**2, axis=1)
    return out


def _energy_parts(trace: Trace) -> tuple[Array, Array, Array]:
    gamma = np.asarray(trace.scenario.gains.Gamma)
    adaptive = 0.5 * np.sum((trace.theta_hat - trace.scenario.robot.theta) ** 2 / gamma, axis=1)
    kinetic = trace.V2 - trace.V1 - adaptive
    return trace.V1, kinetic, adaptive


def _quadrature_error(t: Array, d: Array) -> Array:
    """``SAFETY h^3 / 12 |d''|`` per step: the trapezoid rule's error bound on ``int d``.

    ``|d''|`` on a step is the larger second divided difference of ``d`` at its two ends.
    """
    h = np.diff(t)
    curvature = np.zeros(len(t))
    if len(t) >= 3:
        with np.errstate(invalid="ignore", over="ignore"):
            slopes = np.divide(np.diff(d), h, out=np.zeros_like(h), where=h > 0)
            span = h[:-1] + h[1:]
            curvature[1:-1] = np.abs(
                np.divide(2.0 * np.diff(slopes), span, out=np.zeros_like(span), where=span > 0)
            )
        curvature[0], curvature[-1] = curvature[1], curvature[-2]
    out: Array = SAFETY * h**3 / 12.0 * np.maximum(curvature[:-1], curvature[1:])
    return out


def lyapunov(trace: Trace, tolerance: Array | None = None) -> Verdict:
    """(32) over each step: ``V2(t+h) - V2(t) <= -int_t^{t+h} d + tol``.

    Here ``d = rho + v^T Kv v``.

    The integral is bounded below by the trapezoid rule less its error bound, ``tol`` is the
    step's local error effect on ``V2``. The margin is in units of ``V2(0)``.

    Derivation: docs/explanation/tolerances.md.
    """
    tol = _step_tolerance(trace) if tolerance is None else tolerance
    if len(trace.t) < 2:
        return Verdict("lyapunov", "inconclusive", 0.0, float(trace.t[0]), "no step taken")
    d = _dissipation(trace)
    h = np.diff(trace.t)
    with np.errstate(invalid="ignore", over="ignore"):
        dissipated = 0.5 * h * (d[:-1] + d[1:]) - _quadrature_error(trace.t, d)
    # The trapezoid's error bound rests on the step resolving d: its second divided differences
    # over neighbouring steps stand for d'' on the step. Where d changes by more than its own
    # size over one step (more than a factor of 2: rho ~ 1 / (1 - xi^2) through a bounce), where
    # t does not resolve the step or a neighbour (it stalls in the gap coordinates) or where d
    # is not finite, that model does not hold, and 0 bounds the integral of d >= 0 from below.
    low, high = np.minimum(d[:-1], d[1:]), np.maximum(d[:-1], d[1:])
    with np.errstate(over="ignore", invalid="ignore"):
        blind = (h <= 0) | ~(high <= 2.0 * low)
    blind[1:] |= h[:-1] <= 0
    blind[:-1] |= h[1:] <= 0
    dissipated = np.where(blind | ~np.isfinite(dissipated), 0.0, dissipated)
    excess = np.diff(trace.V2) + dissipated - tol[1:]
    scale = max(float(trace.V2[0]), 1e-12)
    series = np.concatenate(([0.0], -excess / scale))
    series[0] = series[1]
    unjudged = np.concatenate(([False], ~np.isfinite(tol[1:])))
    unjudged[0] = unjudged[1]
    return _verdict(
        "lyapunov",
        series,
        trace.t,
        "(tol - dV2 - dissipation) / V2(0)",
        _ended_early(trace),
        unjudged,
    )


def bounded(trace: Trace, tolerance: Array | None = None) -> Verdict:
    """Theorem 1 (iii): finite signals, and each part of ``V2`` below ``V2(0)`` (+ tolerance).

    ``V2`` is a sum of non-negative terms, so ``V2(t) <= V2(0)`` bounds ``V1`` (hence ``xi``),
    ``v^T Mx v / 2`` (hence ``v``) and ``theta_tilde^T Gamma^-1 theta_tilde / 2``; the tolerance
    is the accumulated per-step tolerance of :func:`lyapunov`.
    """
    tol = _step_tolerance(trace) if tolerance is None else tolerance
    steps = np.where(np.isfinite(tol[1:]), tol[1:], 0.0)
    allowed = trace.V2[0] + np.concatenate(([0.0], np.cumsum(steps)))
    with np.errstate(invalid="ignore", over="ignore"):
        largest = np.max(np.column_stack(_energy_parts(trace)), axis=1)
        series = 1.0 - largest / allowed
    if trace.status.outcome is Outcome.DIVERGED:
        # A run that diverged has signals that are not bounded: violated at its end, whatever
        # the parts of V2 did before (their margins are kept for the recording).
        series = np.where(np.isfinite(series), series, -1.0)
        series[-1] = min(float(series[-1]), -1.0)
        return Verdict("bounded", "violated", -1.0, trace.status.time, str(trace.status), series)
    # After a step whose tolerance is undefined, the accumulated allowance is unknown.
    unjudged = np.cumsum(~np.isfinite(tol)) > 0
    return _verdict(
        "bounded",
        series,
        trace.t,
        "1 - max(V1, kinetic, adaptive) / V2(0)",
        _ended_early(trace),
        unjudged,
    )


def _envelope(trace: Trace, start: float, end: float) -> float:
    """Largest ``max_i |xi_i|`` over ``[start, end]``."""
    inside = (trace.t >= start) & (trace.t <= end)
    return float(np.max(np.abs(trace.xi[inside])))


def convergence(trace: Trace) -> Verdict:
    """Theorem 1 (iv), ``z -> 0``: ``not testable`` on a finite horizon, with the figures why.

    The claim is asymptotic without a rate, and every finite consequence of the proof is (32)
    summed, which :func:`lyapunov` checks. The verdict is ``not testable`` on a completed run
    (``inconclusive`` on a run that ended early), never ``holds``; its detail reports the
    envelope over the first and last quarters of the horizon and how much ``V2`` fell.

    Why: docs/explanation/statuses.md (Not testable: convergence).
    """
    horizon = trace.scenario.horizon
    if not trace.status.completed:
        return Verdict("convergence", "inconclusive", 0.0, trace.status.time, str(trace.status))
    early = _envelope(trace, horizon / 4, horizon / 2)
    late = _envelope(trace, 3 * horizon / 4, horizon)
    detail = (
        f"not testable on a finite horizon: max|xi| over [T/4, T/2] = {early:.4g}, over "
        f"[3T/4, T] = {late:.4g}; V2 {float(trace.V2[0]):.4g} -> {float(trace.V2[-1]):.4g}"
    )
    return Verdict("convergence", "not testable", math.inf, horizon, detail)


def requirement(trace: Trace, given: stl.Requirement) -> Verdict:
    """An STL requirement (:mod:`verification.properties.stl`) on a trace.

    Its margin is the formula's robustness at ``t = 0``, its series the robustness at every step.

    ``violated`` when the robustness is negative (or not finite: a signal that is not, as the
    built-in properties count it); on a run that ended early, only for a formula a prefix
    decides (:func:`verification.properties.stl.decided_on_prefix`), else ``inconclusive``:
    what the run did not reach cannot be said to hold or fail.
    """
    series, witness, decided = stl.monitor(given, trace)
    margin = float(series[0]) if not math.isnan(series[0]) else -1.0
    detail = f"robustness of {given.formula} at t = 0"
    completed = trace.covers_horizon  # a window the run did not reach is not judged
    if margin < 0 and (completed or decided):
        status = "violated"
    elif not completed:
        status = "inconclusive"
        ended = f"t = {float(trace.t[-1]):.6g} s: {trace.status.reason}"
        detail += f"; the run ended before the horizon ({ended})"
    else:
        status = "holds"
    times = np.asarray(trace.t, float)
    return Verdict(given.name, status, margin, witness, detail, series, times, given)


def check_trace(
    trace: Trace,
    names: tuple[str, ...] = TRACE_PROPERTIES,
    requirements: Iterable[stl.Requirement] = (),
) -> dict[str, Verdict]:
    """The trace properties among ``names``, by name.

    They are the built-in ones, and the STL ``requirements`` named there.
    """
    tol = _step_tolerance(trace) if {"lyapunov", "bounded"} & set(names) else None
    table = {
        "barrier": lambda: barrier(trace),
        "constraint": lambda: constraint(trace),
        "region": lambda: region(trace),
        "bounded": lambda: bounded(trace, tol),
        "lyapunov": lambda: lyapunov(trace, tol),
        "convergence": lambda: convergence(trace),
    }
    for given in requirements:
        table[given.name] = functools.partial(requirement, trace, given)
    return _dispatch(table, names, design_of(trace.scenario), "trace")


def trace_verdict(trace: Trace, name: str, requirement: stl.Requirement | None = None) -> Verdict:
    """The verdict of one trace property on a trace.

    The property is the built-in ``name``, or the STL ``requirement`` of that name.
    """
    return check_trace(trace, (name,), () if requirement is None else (requirement,))[name]


def with_series(trace: Trace, verdict: Verdict) -> Verdict:
    """``verdict`` with its margin at every step of ``trace``.

    A trace property's verdict may come without it (a search keeps only what it decides on), and a
    recording plots it.
    """
    if verdict.series is None and verdict.name in TRACE_PROPERTIES:
        series = trace_verdict(trace, verdict.name).series
        return dataclasses.replace(verdict, series=series)
    return verdict
