"""Properties: the claims of Theorem 1 and the steps of its proof, each with a margin.

Every property returns a :class:`Verdict` whose ``margin`` says how far the worst sample was from
violation (negative: violated), so that a search can steer toward near-violations. Trace
properties take their margins at every accepted integration step; state properties sample the
vector field without simulating.

Tolerances, and why:

- ``barrier``, ``constraint``: none. The theorem allows ``|xi|`` arbitrarily close to 1 when
  ``V2(0)`` is large, so only a run that stops at the barrier (the simulator's ``barrier
  reached``: every smaller step crosses it) or a step past it violates them.
- V2 per step (``lyapunov``, ``bounded``): ``SAFETY * sum_i |dV2/dy_i| e_i``, the first-order
  effect on ``V2`` of the local error ``e`` of the step (``Trace.local_error``: on the fast path
  the embedded estimate the step committed, on the reference path what its tolerances allow),
  times ``SAFETY = 10`` because the embedded estimate is an estimate, not a bound (notably where
  ``g`` is only Lipschitz, at ``z = 0``). Only the step's own local error enters: the exact flow
  from the step's start satisfies (32), so the global error committed before it does not. Plus
  twice the rounding of ``V2`` (:func:`v2_rounding`), for the two values a step compares.
- the dissipation ``d = rho + v^T Kv v`` of (32) over a step is integrated by the trapezoid
  rule, less its error bound ``h^3 / 12 max|d''|`` (``d''`` from second divided differences of
  ``d`` over neighbouring steps, times ``SAFETY``): a lower bound of the integral, on steps
  that resolve ``d`` (it changes by at most a factor of 2 over the step, and ``t`` resolves
  the step and its neighbours); on the others (through a bounce, ``rho ~ 1 / (1 - xi^2)``)
  the lower bound ``0`` of the integral of ``d >= 0``.
- ``convergence``: none; Theorem 1 (iv) is not testable on a finite horizon (see
  :func:`convergence`), and the property says so instead of holding.
- state properties: second-order differences in time along the flow with ``h = 1e-6`` s; each
  check allows ``FD_TOLERANCE = 1e-5`` of the size of the terms it compares plus twice the
  differences' own error estimate: truncation ``|D(h) - D(2h)|`` and rounding
  ``ROUNDING |V| / h``, ``ROUNDING = 1e-13`` (a few hundred ulps: ``V`` is computed from the state
  through kinematics, logs and sums). Both matter where the compared rates are tiny next to
  ``V`` itself: near ``z = 0``, or at rest with ``V2`` dominated by ``theta_tilde``.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import ClassVar, TypeVar

import numpy as np
from numpy.typing import NDArray

from controller import Scenario, evaluate, vector_field
from controller.designs import Design, design_of
from controller.robot import matvec
from verification import fastpath
from verification.catalog import (
    STATE_PROPERTIES,
    TRACE_PROPERTIES,
)
from verification.fastpath import fast_path
from verification.properties import stl
from verification.scenarios import SampledStates
from verification.simulation import Outcome, Trace

Array = NDArray[np.float64]
_T = TypeVar("_T", bound=np.generic)

SAFETY = 10.0
FD_STEP = 1e-6
FD_TOLERANCE = 1e-5
ROUNDING = 1e-13
C1_TOLERANCE = 1e-5
C1_OFFSET = 1e-6


@dataclass(frozen=True)
class Verdict:
    """Outcome of one property on one trace or one set of sampled states.

    ``status`` is ``holds``, ``violated``, ``inconclusive`` (the trace ended before the
    horizon for a reason that says nothing about the property), ``not testable`` (the
    claim cannot be decided on any finite trace; see :func:`convergence`) or ``not
    applicable`` (the scenario's design makes no such claim, e.g. ``barrier`` on a design
    without a barrier; :func:`not_applicable`). ``margin`` is the
    worst margin (negative when violated), ``time`` when it occurred (``nan`` for state
    properties), and ``series`` the margin at every accepted step, for trace properties; for
    state properties the margin at each sampled state (the least over its checks), at the
    sampled times ``series_time``.
    """

    name: str
    status: str
    margin: float
    time: float
    detail: str
    series: Array | None = field(default=None, repr=False, compare=False)
    series_time: Array | None = field(default=None, repr=False, compare=False)

    @property
    def violated(self) -> bool:
        """Whether the property failed."""
        return self.status == "violated"


def not_applicable(name: str, design: Design) -> Verdict:
    """The verdict of a property the design makes no claim of: never ``holds``."""
    return Verdict(
        name,
        "not applicable",
        math.inf,
        math.nan,
        f"the {design.name} design makes no such claim ({design.summary})",
    )


def _worst_sample(
    name: str, candidates: list[tuple[Array, Callable[[int], str]]], t: Array
) -> Verdict:
    """The state-property verdict of the lowest margin among ``(margins, describe)`` pairs.

    Its series is each sample's least margin over the pairs, at the sampled times ``t``.
    """
    worst, detail = math.inf, ""
    for margin, describe in candidates:
        j = int(np.argmin(margin))
        if margin[j] < worst:
            worst, detail = float(margin[j]), describe(j)
    series = np.min([margin for margin, _ in candidates], axis=0)
    status = "violated" if worst < 0 else "holds"
    return Verdict(name, status, worst, math.nan, detail, series, np.asarray(t, float))


def _verdict(
    name: str,
    series: Array,
    t: Array,
    detail: str,
    ended_early: bool = False,
    unjudged: NDArray[np.bool_] | None = None,
) -> Verdict:
    """The verdict of a margin series; a non-finite margin counts as a violation (-1).

    ``unjudged`` marks steps no margin could be computed for (they are left out of the
    minimum); a property that is not violated elsewhere is then ``inconclusive``, like one on
    a run that ended early: what was not looked at cannot be said to hold.
    """
    finite = np.where(np.isfinite(series), series, -1.0)
    if unjudged is not None and unjudged.any():
        finite = np.where(unjudged, np.inf, finite)
        detail += f" ({int(unjudged.sum())} steps could not be judged)"
        ended_early = True
    k = int(np.argmin(finite))
    margin = float(finite[k])
    if not math.isfinite(margin):
        return Verdict(name, "inconclusive", 0.0, float(t[0]), detail, finite)
    status = "violated" if margin < 0 else ("inconclusive" if ended_early else "holds")
    return Verdict(name, status, margin, float(t[k]), detail, finite)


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
    """Whether the run ended before the horizon (or covers only a prefix of it): a claim over
    ``[0, T]`` cannot hold on it.

    (``barrier`` and ``constraint`` are violated by a stop at the barrier; every other property
    is inconclusive on such a run unless a step before the stop violates it.)
    """
    return not trace.covers_horizon


def position_size(scenario: Scenario, xd: Array) -> Array:
    """The size of the terms ``z = x - xd`` is computed from, per axis: its rounding scale.

    ``x = base + l1 c1 + l2 c12`` (forward kinematics) is a sum of terms of size
    ``|base_i| + l1 + l2``, so its rounding is ``ROUNDING`` of that, not of ``|x|``, which may be 0.
    """
    robot = scenario.robot
    out: Array = np.abs(np.asarray(robot.base)) + robot.l1 + robot.l2 + np.abs(xd)
    return out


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
    """``rho + v^T Kv v`` of (32) at every step, ``rho`` the design's (``sum kappa_z xi^4 / (1 -
    xi^2)`` for a log barrier, with ``1 - xi^2`` from the run's exact ``1 - |xi|``)."""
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
    """(32) over each step: ``V2(t+h) - V2(t) <= -int_t^{t+h} d + tol``, ``d = rho + v^T Kv v``.

    The integral is bounded below by the trapezoid rule less its error bound (see the module
    docstring), ``tol`` is the step's local error effect on ``V2``. The margin is in units of
    ``V2(0)``.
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

    The claim is asymptotic and the proof gives it no rate (Barbalat's lemma), so no finite
    run contradicts it. Every finite-horizon consequence the proof does give, such as
    ``int_0^T rho dt <= V2(0) - V2(T)``, is (32) summed over the run, so a check of it could
    never fail where :func:`lyapunov` passes. Nor does the envelope of ``xi`` tell converging
    from non-converging loops on affordable horizons: on the paper's scenarios the corrected
    law's own envelope is flat over 480 s (``max|xi|`` 0.0320 -> 0.0315 on paper-static), as
    flat as three loops that do not converge (frozen adaptation 0.0333, no feed-forward 0.0236,
    the printed law 0.0372), because its error decays on the timescale of its adaptation
    (``theta_hat_1`` moves from 0 to 0.04 of 1.5 kg in 480 s). A test that failed on those
    three would fail on the correct controller too.

    The verdict is therefore ``not testable`` on a completed run (``inconclusive`` on a run
    that ended early), never ``holds``; its detail reports the envelope over the first and
    last quarters of the horizon and how much ``V2`` fell, so that a reader sees the figures.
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
    """An STL requirement (:mod:`verification.properties.stl`) on a trace: its margin is the formula's
    robustness at ``t = 0``, its series the robustness at every step.

    ``violated`` when the robustness is negative (or not finite: a signal that is not, as the
    built-in properties count it); on a run that ended early, only for a formula a prefix
    decides (:func:`verification.properties.stl.decided_on_prefix`), else ``inconclusive``: what the run
    did not reach cannot be said to hold or fail.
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
    return Verdict(given.name, status, margin, witness, detail, series, np.asarray(trace.t, float))


def check_trace(trace: Trace, names: tuple[str, ...] = TRACE_PROPERTIES) -> dict[str, Verdict]:
    """The trace properties among ``names``, by name."""
    tol = _step_tolerance(trace) if {"lyapunov", "bounded"} & set(names) else None
    table = {
        "barrier": lambda: barrier(trace),
        "constraint": lambda: constraint(trace),
        "region": lambda: region(trace),
        "bounded": lambda: bounded(trace, tol),
        "lyapunov": lambda: lyapunov(trace, tol),
        "convergence": lambda: convergence(trace),
    }
    for name, given in stl.REGISTERED.items():  # STL requirements of this process
        table[name] = functools.partial(requirement, trace, given)
    return _dispatch(table, names, design_of(trace.scenario), "trace")


def with_series(trace: Trace, verdict: Verdict) -> Verdict:
    """``verdict`` with its margin at every step of ``trace``: a trace property's verdict may
    come without it (a search keeps only what it decides on), and a recording plots it."""
    if verdict.series is None and verdict.name in TRACE_PROPERTIES:
        series = check_trace(trace, (verdict.name,))[verdict.name].series
        return dataclasses.replace(verdict, series=series)
    return verdict


# -- state properties ----------------------------------------------------------------------


def _kernel_rows(scenario: Scenario, t: Array, y: Array) -> dict[str, Array]:
    rows = fast_path(scenario).signals_along(
        np.ascontiguousarray(t, float), np.ascontiguousarray(y, float)
    )
    return {name: rows[:, i] for i, name in enumerate(fastpath.SIGNALS)}


def _kernel_field(scenario: Scenario, t: Array, y: Array) -> Array:
    path = fast_path(scenario)
    out = np.full((len(t), 6), np.nan)
    for j in range(len(t)):
        path.rhs(float(t[j]), np.ascontiguousarray(y[j], dtype=float), out[j])
    return out


def _controller_rows(scenario: Scenario, t: Array, y: Array) -> dict[str, Array]:
    """The signals the state properties read, by the kernel's names, from ``controller/``."""
    with np.errstate(all="ignore"):
        s = evaluate(scenario, np.asarray(t, float), y[:, 0:2], y[:, 2:4], y[:, 4:6])
    pairs = {
        "x": s.x, "xdot": s.xdot, "xd": s.xd, "z": s.z, "xi": s.xi, "ka": s.limits.k_a,
        "kb": s.limits.k_b, "kc": s.kc, "alpha": s.alpha, "v": s.v, "tau": s.tau, "g": s.g,
    }  # fmt: skip
    out = {f"{name}{i + 1}": value[:, i] for name, value in pairs.items() for i in (0, 1)}
    return {**out, "V1": s.V1, "V2": s.V2}


def _controller_field(scenario: Scenario, t: Array, y: Array) -> Array:
    with np.errstate(all="ignore"):
        out: Array = vector_field(scenario, np.asarray(t, float), np.asarray(y, float))
    return out


@dataclass(frozen=True)
class Implementation:
    """Where the state properties read the closed loop: its signals (by the names of
    ``fastpath.SIGNALS``) and its field, at times ``t`` and states ``y``."""

    name: str
    signals: Callable[[Scenario, Array, Array], dict[str, Array]]
    field: Callable[[Scenario, Array, Array], Array]


#: The compiled kernel, which every search reads, and ``controller/``, which a state property's
#: violation is re-evaluated on (:func:`verification.rechecks._counterexample.check_faithful`).
KERNEL = Implementation("the compiled kernel", _kernel_rows, _kernel_field)
CONTROLLER = Implementation("controller/", _controller_rows, _controller_field)


def _signals(scenario: Scenario, t: Array, y: Array) -> dict[str, Array]:
    return KERNEL.signals(scenario, t, y)


def state_signals(scenario: Scenario, states: SampledStates) -> dict[str, Array]:
    """Every closed-loop signal of the kernel (``xi1``, ``v1``, ``V2``, ... of
    ``fastpath.SIGNALS``) at each sampled state."""
    return _signals(scenario, states.t, states.y)


def kernel_alpha(scenario: Scenario, t: Array, y: Array) -> Array:
    """``alpha`` of (20) as the compiled kernel computes it for the law as run, shape ``(n, 2)``."""
    return _pairs(_signals(scenario, t, y), "alpha")


def _pairs(signals: dict[str, Array], name: str) -> Array:
    return np.column_stack((signals[f"{name}1"], signals[f"{name}2"]))


def _moved(
    scenario: Scenario,
    states: SampledStates,
    positions: list[Array],
    implementation: Implementation,
) -> list[dict[str, Array]]:
    """The signals at each sample with the end-effector at each of ``positions`` (``(n, 2)``
    each, the rest of the state as sampled), from one inverse kinematics and one call of the
    closed loop: both are row by row, so the values are those of one call per position."""
    count = len(states.t)
    q = scenario.robot.inverse_kinematics(np.concatenate(positions), scenario.elbow)
    rest = np.tile(states.y[:, 2:], (len(positions), 1))
    rows = implementation.signals(
        scenario, np.tile(states.t, len(positions)), np.column_stack((q, rest))
    )
    return [
        {name: values[j * count : (j + 1) * count] for name, values in rows.items()}
        for j in range(len(positions))
    ]


def alpha_c1(
    scenario: Scenario,
    states: SampledStates,
    offset: float = C1_OFFSET,
    implementation: Implementation = KERNEL,
) -> Verdict:
    """``alpha_i`` and ``d alpha_i / d z_i`` continuous at ``z_i = 0`` (20), for the law as run.

    At each sampled time and axis, the end-effector is placed at ``z_i = 0`` and at
    ``z_i = +-eps`` (``eps = offset min(ka_i, kb_i)``), the other axis at its sampled position, and
    the one-sided difference quotients of ``alpha_i`` must agree within ``C1_TOLERANCE (1 +
    |slope|)``: rounding in them is ~1e-8 relative, while a jump of ``d alpha / dz`` of the size
    of the damping term (``>= sqrt(lambda)``) exceeds it by orders of magnitude.
    """
    base = implementation.signals(scenario, states.t, states.y)
    x, xd = _pairs(base, "x"), _pairs(base, "xd")
    positions = []
    for axis in (0, 1):
        k = np.minimum(_pairs(base, "ka")[:, axis], _pairs(base, "kb")[:, axis])
        for shift in (-offset * k, 0.0 * k, offset * k):
            position = x.copy()
            position[:, axis] = xd[:, axis] + shift
            positions.append(position)
    moved = _moved(scenario, states, positions, implementation)
    candidates: list[tuple[Array, Callable[[int], str]]] = []
    for axis in (0, 1):
        rows = moved[3 * axis : 3 * axis + 3]
        a_minus, a_zero, a_plus = (_pairs(r, "alpha")[:, axis] for r in rows)
        z_minus, z_zero, z_plus = (_pairs(r, "z")[:, axis] for r in rows)
        left = (a_zero - a_minus) / (z_zero - z_minus)
        right = (a_plus - a_zero) / (z_plus - z_zero)
        tolerance = C1_TOLERANCE * (1.0 + np.abs(left))
        margin = (tolerance - np.abs(right - left)) / tolerance

        def describe(j: int, axis: int = axis, left: Array = left, right: Array = right) -> str:
            return (
                f"axis {axis + 1} at t = {states.t[j]:.4g}: d alpha/dz = {left[j]:.6g} (z -> 0-) "
                f"vs {right[j]:.6g} (z -> 0+)"
            )

        candidates.append((margin, describe))
    return _worst_sample("alpha_c1", candidates, states.t)


def _flow_rates(
    scenario: Scenario,
    states: SampledStates,
    field_: Array,
    step: float,
    implementation: Implementation,
) -> tuple[dict[str, Array], dict[str, Array]]:
    """``V1_dot``, ``V2_dot`` and ``alpha_dot`` along the flow, and their estimated errors.

    Second-order differences with steps ``h`` and ``2h``; the error returned is ``|D(h) - D(2h)|``
    (three times the Richardson estimate of ``D(h)``'s truncation error) plus the rounding
    ``ROUNDING |f| / h`` of differencing values of size ``|f|`` (for ``V1`` also the rounding
    it inherits from ``z``, which dominates near ``z = 0``). ``V1 = sum_i V1_i(xi_i)``
    is only C1 where ``z_i`` changes sign (its second derivative jumps from ``1/ka_i^2`` to
    ``1/kb_i^2``), so each ``V1_i`` uses the central stencil when ``z_i`` keeps its side over it,
    else a one-sided stencil that stays on one side. ``V2 - V1`` and ``alpha`` are C2 at
    ``z = 0`` and use the central stencil.
    """
    offsets = range(-4, 5)
    design = design_of(scenario)
    # One evaluation of every stencil point: the signals are row by row, so the same values
    # as one call per offset, without nine calls' overhead.
    count = len(states.t)
    stacked = implementation.signals(
        scenario,
        np.concatenate([states.t + k * step for k in offsets]),
        np.concatenate([states.y + k * step * field_ for k in offsets]),
    )

    def split(values: NDArray[_T]) -> dict[int, NDArray[_T]]:
        return {k: values[j * count : (j + 1) * count] for j, k in enumerate(offsets)}

    columns = {name: split(values) for name, values in stacked.items()}
    rows = {k: {name: column[k] for name, column in columns.items()} for k in offsets}
    # V1_i(xi_i) at every stencil point, and the side of z_i = 0 it is on, once for both steps.
    parts = {axis: split(design.shape(stacked["xi" + axis])) for axis in ("1", "2")}
    sides = {axis: split(stacked["z" + axis] > 0) for axis in ("1", "2")}

    def central(values: dict[int, Array], m: int) -> Array:
        out: Array = (values[m] - values[-m]) / (2 * m * step)
        return out

    def v1_rate(m: int) -> Array:
        total = np.zeros(len(states.t))
        for axis in ("1", "2"):
            part, side = parts[axis], sides[axis]

            def keeps(span: tuple[int, ...], side: dict[int, NDArray[np.bool_]] = side) -> Array:
                out: Array = np.all([side[k] == side[span[0]] for k in span], axis=0)
                return out

            forward = (-3 * part[0] + 4 * part[m] - part[2 * m]) / (2 * m * step)
            backward = (3 * part[0] - 4 * part[-m] + part[-2 * m]) / (2 * m * step)
            total += np.where(
                keeps((-m, 0, m)),
                central(part, m),
                np.where(
                    keeps((0, m, 2 * m)),
                    forward,
                    np.where(keeps((-2 * m, -m, 0)), backward, central(part, m)),
                ),
            )
        return total

    def others(m: int) -> tuple[Array, Array]:
        rest = central({k: rows[k]["V2"] - rows[k]["V1"] for k in offsets}, m)
        alpha = np.column_stack(
            [central({k: rows[k]["alpha" + axis] for k in offsets}, m) for axis in ("1", "2")]
        )
        return rest, alpha

    fine, coarse = v1_rate(1), v1_rate(2)
    (rest_fine, alpha_fine), (rest_coarse, alpha_coarse) = others(1), others(2)
    rates = {"V1": fine, "V2": fine + rest_fine, "alpha": alpha_fine}
    noise = ROUNDING / step
    alpha_0 = np.column_stack((rows[0]["alpha1"], rows[0]["alpha2"]))
    # V1 ~ z^2 / 2k^2 inherits the rounding of z = x - xd, ROUNDING position_size, times
    # dV1/dz ~ |z| / k^2 at each point of the stencil: near z = 0 that, not ROUNDING |V1|, is
    # V1's own rounding (at the centre z may be 0 while the points around it are not).
    centre = rows[0]
    size = position_size(scenario, np.column_stack((centre["xd1"], centre["xd2"])))
    inherited = sum(
        np.max([np.abs(rows[k]["z" + a]) for k in offsets], axis=0)
        / np.minimum(centre["ka" + a], centre["kb" + a]) ** 2
        * size[:, i]
        for i, a in enumerate(("1", "2"))
    )
    v1_noise = noise * (np.abs(centre["V1"]) + inherited)
    errors = {
        "V1": np.abs(fine - coarse) + v1_noise,
        "V2": np.abs(fine + rest_fine - coarse - rest_coarse)
        + noise * np.abs(centre["V2"])
        + v1_noise,
        "alpha": np.abs(alpha_fine - alpha_coarse) + noise * np.abs(alpha_0),
    }
    return rates, errors


def _proof_checks(
    scenario: Scenario, states: SampledStates, step: float, implementation: Implementation
) -> dict[str, tuple[Array, Array, Array]]:
    """Each step of the proof at each sample: ``(excess, scale, error)`` (see proof_steps)."""
    robot, gains = scenario.robot, scenario.gains
    count = len(states.t)
    field_ = implementation.field(scenario, states.t, states.y)
    centre = implementation.signals(scenario, states.t, states.y)
    rates, errors = _flow_rates(scenario, states, field_, step, implementation)
    v1_dot, v2_dot, alpha_dot = rates["V1"], rates["V2"], rates["alpha"]
    e1, e2 = errors["V1"], errors["V2"]

    reference, limits_ = scenario.signals_at(states.t)
    design = design_of(scenario)
    limits = design.limits(scenario, limits_, reference)
    z, v, alpha = _pairs(centre, "z"), _pairs(centre, "v"), _pairs(centre, "alpha")
    q, qdot, theta_hat = states.y[:, 0:2], states.y[:, 2:4], states.y[:, 4:6]
    jac = robot.jacobian(q)
    xdot = matvec(jac, qdot)
    k = np.where(z > 0, limits.k_b, limits.k_a)
    k_dot = np.where(z > 0, limits.k_b_dot, limits.k_a_dot)
    xi = z / k
    weight = design.slope(z, limits)
    kz = np.asarray(gains.Kz)
    checks: dict[str, tuple[Array, Array, Array]] = {}

    eq19 = np.sum(weight * (xdot - reference.xd_dot - z * k_dot / k), axis=1)
    # z = x - xd carries a rounding error ~ ROUNDING position_size, which (19) and (22) divide by
    # k^2: near z = 0 that, not the finite differences, sets what can be told apart from zero.
    speeds = np.abs(xdot) + np.abs(reference.xd_dot) + np.abs(z * k_dot / k)
    floor = np.sum(ROUNDING * position_size(scenario, reference.xd) / k**2 * speeds, axis=1)
    checks["(19)"] = (np.abs(v1_dot - eq19), np.abs(v1_dot) + np.abs(eq19), e1 + floor)
    # (21) as the controller uses it: with alpha of (20) as run, each axis' share of V1_dot
    # without v, w (alpha - xd_dot - z k_dot / k) + kz xi^4 / (1 - xi^2), equals
    # -xi^2 (S + k_dot / k) / (1 - xi^2), which (21) makes non-positive.
    rho_axes = design.dissipation(xi, kz)
    share = weight * (alpha - reference.xd_dot - z * k_dot / k) + rho_axes
    size = np.abs(weight) * (np.abs(alpha) + np.abs(reference.xd_dot) + np.abs(z * k_dot / k))
    size += rho_axes
    # Rounding: alpha carries ~ROUNDING |xd_dot| (alpha ~ xd_dot near z = 0), and z = x - xd
    # carries ROUNDING position_size, which the weight divides by k^2 as in (19).
    rounding = ROUNDING * (
        np.abs(weight) * (np.abs(alpha) + np.abs(reference.xd_dot))
        + position_size(scenario, reference.xd)
        / k**2
        * (np.abs(alpha - reference.xd_dot) + np.abs(z * k_dot / k))
    )
    worst = np.argmax(share / (FD_TOLERANCE * size + 2 * rounding + 1e-300), axis=1)
    pick = np.arange(count), worst
    checks["(21)"] = (share[pick], size[pick], rounding[pick])
    rho = np.sum(rho_axes, axis=1)
    cross = np.sum(weight * v, axis=1)
    checks["(22)"] = (v1_dot - (-rho + cross), np.abs(v1_dot) + rho + np.abs(cross), e1 + floor)
    theta = np.broadcast_to(robot.theta, q.shape)
    psi_theta = matvec(robot.regressor(alpha_dot, alpha, q, qdot), theta)
    psi_error = matvec(robot.regressor(errors["alpha"], 0 * alpha, q, qdot), theta)
    f = np.linalg.solve(np.swapaxes(jac, -1, -2), _pairs(centre, "tau")[..., None])[..., 0]
    adapt = np.sum((theta_hat - robot.theta) * field_[:, 4:6] / np.asarray(gains.Gamma), axis=1)
    eq27 = np.sum(v * (f - psi_theta), axis=1) + adapt + v1_dot
    scale27 = np.sum(np.abs(v * f) + np.abs(v * psi_theta), axis=1) + np.abs(adapt) + np.abs(v1_dot)
    error27 = e2 + e1 + np.sum(np.abs(v * psi_error), axis=1)
    checks["(27)"] = (np.abs(v2_dot - eq27), scale27 + np.abs(v2_dot), error27)
    damping = np.sum(np.asarray(gains.Kv) * v**2, axis=1)
    checks["(32)"] = (v2_dot + rho + damping, np.abs(v2_dot) + rho + damping, e2)
    checks["(31)"] = _coupling_check(scenario, states, centre, implementation)
    return checks


#: Step of the differences of ``V1`` in ``z_i`` for (31), as a share of the room ``z_i`` has on
#: its side (``k_i - |z_i|``, at most ``k_i``): the stencil ``+-2h`` stays inside the barrier.
COUPLING_STEP = 1e-4


def _coupling_check(
    scenario: Scenario,
    states: SampledStates,
    centre: dict[str, Array],
    implementation: Implementation,
) -> tuple[Array, Array, Array]:
    """(31), ``g_i = -dV1/dz_i``, for the coupling the kernel feeds back, per sample.

    The end-effector is moved along each axis by ``+-h`` and ``+-2h`` at fixed time
    (``h = COUPLING_STEP (k_i - |z_i|)``), and ``dV1/dz_i`` is the central difference over the
    ``z_i`` the kernel then sees. Its error is ``|D(h) - D(2h)|`` (truncation, and the kink
    of ``V1''`` at ``z_i = 0``, which makes ``D`` first-order there) plus the rounding of
    ``V1`` and of ``z`` (``ROUNDING |V1| / h`` and ``ROUNDING sum_j position_size_j |g_j| / h``:
    moving one axis through the kinematics moves the other by its rounding) and
    what ``g`` inherits from the rounding of ``z`` (``ROUNDING position_size |dg/dz|``, which
    dominates at ``z = 0``, as in (19)). The axis with the larger excess is reported.
    """
    x, z = _pairs(centre, "x"), _pairs(centre, "z")
    k = np.where(z > 0, _pairs(centre, "kb"), _pairs(centre, "ka"))
    g = _pairs(centre, "g")
    size = position_size(scenario, _pairs(centre, "xd"))
    excess, scale, error = (np.zeros_like(z) for _ in range(3))
    steps = [COUPLING_STEP * np.minimum(k[:, a] - np.abs(z[:, a]), k[:, a]) for a in (0, 1)]
    shifts = [(axis, m) for axis in (0, 1) for m in (-2, -1, 1, 2)]
    positions = []
    for axis, m in shifts:
        position = x.copy()
        position[:, axis] += m * steps[axis]
        positions.append(position)
    moved = dict(zip(shifts, _moved(scenario, states, positions, implementation), strict=True))
    for axis in (0, 1):
        h = steps[axis]
        values = {
            m: (
                moved[axis, m]["V1"],
                moved[axis, m][f"z{axis + 1}"],
                moved[axis, m][f"g{axis + 1}"],
            )
            for m in (-2, -1, 1, 2)
        }

        fine, coarse = (
            (values[m][0] - values[-m][0]) / (values[m][1] - values[-m][1]) for m in (1, 2)
        )
        # g itself inherits z's rounding through its own slope dg/dz (1/k^2 at z = 0).
        g_slope = np.abs(values[1][2] - values[-1][2]) / np.abs(values[1][1] - values[-1][1])
        noise = ROUNDING * (
            (np.abs(centre["V1"]) + np.sum(size * np.abs(g), axis=1)) / h + size[:, axis] * g_slope
        )
        excess[:, axis] = np.abs(g[:, axis] + fine)
        scale[:, axis] = np.abs(g[:, axis]) + np.abs(fine)
        error[:, axis] = np.abs(fine - coarse) + noise
    worst = np.argmax(excess / (FD_TOLERANCE * scale + 2 * error + 1e-300), axis=1)
    pick = np.arange(len(states.t)), worst
    return excess[pick], scale[pick], error[pick]


class _Last:
    """The inputs and result of the last :func:`_margins`: the i.i.d. phase asks for a draw's
    margins twice, for its verdict (:func:`proof_steps`) and for its tally per step
    (:func:`proof_margins`), and they are a pure function of the same objects."""

    key: ClassVar[tuple[object, ...] | None] = None
    value: ClassVar[dict[str, tuple[Array, Array, Array]]] = {}


def _margins(
    scenario: Scenario, states: SampledStates, step: float, implementation: Implementation
) -> dict[str, tuple[Array, Array, Array]]:
    """``(margin, excess, scale)`` of each step of the proof at each sample."""
    key = (scenario, states, step, implementation)  # the states by identity: arrays inside
    if _Last.key is not None and all(a is b for a, b in zip(_Last.key, key, strict=True)):
        return _Last.value
    out = {}
    checks = _proof_checks(scenario, states, step, implementation)
    for name, (excess, scale, error) in checks.items():
        tolerance = FD_TOLERANCE * scale + 2 * error + 1e-300
        out[name] = (np.maximum((tolerance - excess) / tolerance, -1e6), excess, scale)
    _Last.key, _Last.value = key, out
    return out


def proof_margins(
    scenario: Scenario,
    states: SampledStates,
    step: float = FD_STEP,
    implementation: Implementation = KERNEL,
) -> dict[str, Array]:
    """The margin of each step of the proof (``"(19)"``, ``"(21)"``, ...) at each sample."""
    found = _margins(scenario, states, step, implementation)
    return {name: margin for name, (margin, _, _) in found.items()}


def proof_steps(
    scenario: Scenario,
    states: SampledStates,
    step: float = FD_STEP,
    implementation: Implementation = KERNEL,
) -> Verdict:
    """The derivation of Section III at sampled states, against finite differences along the flow.

    ``V1_dot`` and ``V2_dot`` are central differences of ``V1`` and ``V2`` along the closed-loop
    vector field of the law as run; against them: the identity (19), the inequality (21) as the
    controller's ``alpha`` uses it, the bound (22), the identity (27) (with the true rate of
    ``alpha`` and ``psi theta = Mx alpha_dot + Cx alpha``) and the bound (32). And (31): the
    coupling ``g`` the control law feeds back is ``-dV1/dz`` of the design's own ``V1``
    (:func:`_coupling_check`), which is what cancels the cross term of (22) in (27). Each allows
    ``FD_TOLERANCE`` of the size of the terms it compares plus twice their estimated error;
    margins are in units of that allowance.
    """
    candidates: list[tuple[Array, Callable[[int], str]]] = []
    for name, (margin, excess, scale) in _margins(scenario, states, step, implementation).items():

        def describe(j: int, name: str = name, excess: Array = excess, scale: Array = scale) -> str:
            return (
                f"{name} at sample {j} (t = {states.t[j]:.4g}): "
                f"excess {excess[j]:.3e}, scale {scale[j]:.3e}"
            )

        candidates.append((margin, describe))
    return _worst_sample("proof_steps", candidates, states.t)


def check_states(
    scenario: Scenario,
    states: SampledStates,
    names: tuple[str, ...] = STATE_PROPERTIES,
    step: float = FD_STEP,
    implementation: Implementation = KERNEL,
) -> dict[str, Verdict]:
    """The state properties among ``names``, by name; ``step`` is the finite-difference step,
    ``implementation`` the closed loop they read (the compiled kernel, or ``controller/``)."""
    table = {
        "alpha_c1": lambda: alpha_c1(scenario, states, implementation=implementation),
        "proof_steps": lambda: proof_steps(scenario, states, step, implementation),
    }
    return _dispatch(table, names, design_of(scenario), "state")


def _dispatch(
    table: dict[str, Callable[[], Verdict]], names: tuple[str, ...], design: Design, kind: str
) -> dict[str, Verdict]:
    """Each of ``names`` checked by ``table``, or not applicable to ``design``.

    Raises
    ------
    ValueError
        For a name that is no property of ``kind``: a catalogued property without its check
        here, or a name of the other kind.
    """
    unknown = [name for name in names if name not in table]
    if unknown:
        raise ValueError(f"no {kind} property {unknown[0]!r}; {kind} properties: {list(table)}")
    return {
        name: not_applicable(name, design) if name in design.not_applicable else table[name]()
        for name in names
    }


#: How the state properties are re-checked: with a different finite-difference step, so that
#: an artifact of rounding (which scales like 1/step) or of truncation (like step^2) changes
#: while a real defect does not. ``alpha_c1``: offsets 100 times larger (rounding 100 times
#: smaller; the cubic term's share of the slope, 3 kz eps^2, stays below 1e-6 of it).
#: ``proof_steps``: a step 10 times larger (rounding allowance 10 times smaller; the
#: truncation error is estimated by the differences themselves).
STATE_RECHECK = {"alpha_c1": ("offset", 1e-4), "proof_steps": ("step", FD_STEP * 10)}


def recheck_states(scenario: Scenario, states: SampledStates, name: str) -> tuple[str, Verdict]:
    """State property ``name`` again with its :data:`STATE_RECHECK` step: how, and the verdict."""
    what, value = STATE_RECHECK[name]
    checks: dict[str, Callable[[], Verdict]] = {
        "alpha_c1": lambda: alpha_c1(scenario, states, offset=value),
        "proof_steps": lambda: proof_steps(scenario, states, step=value),
    }
    return f"finite differences, {what} {value:g}", checks[name]()
