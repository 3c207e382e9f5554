"""Simulation: a scenario in, one frozen :class:`Trace` out, by a fast or a reference path."""

from __future__ import annotations

import enum
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from controller import Scenario, evaluate, initial_state, saturated
from controller.designs import design_of
from verification import fastpath
from verification.catalog import check_tolerances
from verification.fastpath import FastPath, fast_path
from verification.simulation import _reference

Array = NDArray[np.float64]

#: Integrators of the reference path: the ``scipy.integrate`` solvers of that name.
REFERENCE_METHODS = _reference.SOLVERS


class Outcome(enum.Enum):
    """How a simulation ended."""

    COMPLETED = "completed"
    BARRIER_REACHED = "barrier reached"
    DIVERGED = "diverged"
    BUDGET_EXHAUSTED = "step budget exhausted"


@dataclass(frozen=True)
class Status:
    """How and when a run ended, and why when it ended early."""

    outcome: Outcome
    time: float
    reason: str

    @property
    def completed(self) -> bool:
        """Whether the run reached the scenario's horizon."""
        return self.outcome is Outcome.COMPLETED

    def __str__(self) -> str:
        text = f"{self.outcome.value} at t = {self.time:.6g} s"
        return f"{text}: {self.reason}" if self.reason else text


@dataclass(frozen=True)
class Trace:
    """A closed-loop run: the scenario, how it ended, and every signal at every accepted step.

    Arrays are read-only, indexed by time first; vectors have shape ``(len(t), 2)``.
    ``V2`` uses the true parameters (eq. 24). ``u`` holds the gap coordinates of the rows the
    run integrated in them (:func:`verification.fastpath._kernel.evaluate`: once a run comes within
    a step of a barrier it goes on in them), ``nan`` on the rows integrated in the joint angles;
    ``q`` is always the joint angles (recovered from ``u``, rounded, on those rows). ``gap`` is
    ``1 - |xi_i|`` and ``room`` is ``kc_i - |x_i|`` in m, per axis: the barrier's and the
    constraint's margins, exact to the last bit on the rows in the gap coordinates, where ``xi``
    and ``x`` round to the barrier once the distance is below their resolution.
    ``local_error[k]`` bounds, per component of the state as integrated (``[q, qdot,
    theta_hat]``, or ``[u, qdot, theta_hat]`` on a row in the gap coordinates), the local error
    of the step that ended at ``t[k]``: on the fast path what that step committed
    (``local_error_kind = "committed"``: see :func:`_committed_error`); on the reference path,
    whose solver does not expose it, what the error control allows, ``sqrt(n) (atol + rtol
    |y|)`` (``"allowed"``); on a step where some ``z_i`` changes sign, at least the kink bound
    of :func:`_kink_error`. Solver statistics: ``accepted``, ``rejected`` steps and
    right-hand-side ``evaluations``.
    """

    scenario: Scenario
    status: Status
    method: str
    rtol: float
    atol: float
    t: Array
    q: Array
    qdot: Array
    x: Array
    xdot: Array
    xd: Array
    z: Array
    xi: Array
    ka: Array
    kb: Array
    kc: Array
    alpha: Array
    v: Array
    g: Array
    theta_hat: Array
    tau: Array
    V1: Array
    V2: Array
    gap: Array
    room: Array
    u: Array
    local_error: Array
    local_error_kind: str
    accepted: int
    rejected: int
    evaluations: int

    @property
    def tau_applied(self) -> Array:
        """The torque the plant received at each step: ``tau`` (the law's) cut to the limit."""
        return saturated(self.tau, self.scenario.torque_limit)

    @property
    def covers_horizon(self) -> bool:
        """Whether the run completed and its last step is at the scenario's horizon.

        That is what a claim over ``[0, T]`` (or a requirement's window in it) needs to be judged.
        """
        return self.status.completed and reaches(float(self.t[-1]), self.scenario.horizon)


class IncompleteRun(RuntimeError):
    """A run whose integrator reported it complete before the end of its interval.

    It is a defect of the harness, never a finding about the controller (its message names the
    scenario's path, the last time and the interval).
    """


def reaches(end: float, stop: float) -> bool:
    """Whether a run's last time ``end`` is at ``stop`` or past it.

    This holds up to the rounding of the time steps that sum to it (``t + (stop - t)`` can round a
    few units in the last place short of ``stop``).
    """
    return end >= stop - 4.0 * float(np.spacing(stop))


#: The defaults of a run (:func:`simulate`, :func:`fast_run`): the tolerances of the local
#: error and the budgets of steps and of the state's size.
DEFAULT_RTOL, DEFAULT_ATOL, STEP_BUDGET, STATE_BOUND = 1e-8, 1e-10, 1_000_000, 1e6


def fast_run(
    scenario: Scenario,
    *,
    rtol: float = DEFAULT_RTOL,
    atol: float = DEFAULT_ATOL,
    max_steps: int = STEP_BUDGET,
    max_state: float = STATE_BOUND,
    stop: float | None = None,
    region: bool = False,
) -> tuple[int, Array, Array, Array, int, int, int, int]:
    """The compiled integrator's own run of a scenario, before any signal is derived.

    It is the fast path of :func:`simulate` and returns ``(status, t, y, errors, accepted, rejected,
    evaluations, switched)`` as :func:`verification.fastpath._kernel.integrate` returns it; with
    ``region``, the run is ended (``LEFT_REGION``) at the first step in the joint coordinates that
    leaves ``|x_i| < kc_i``.
    """
    return fast_run_from(
        fast_path(scenario),
        initial_state(scenario),
        scenario.horizon,
        rtol=rtol,
        atol=atol,
        max_steps=max_steps,
        max_state=max_state,
        stop=stop,
        region=region,
    )


def fast_run_from(
    path: FastPath,
    state: Array,
    horizon: float,
    *,
    rtol: float = DEFAULT_RTOL,
    atol: float = DEFAULT_ATOL,
    max_steps: int = STEP_BUDGET,
    max_state: float = STATE_BOUND,
    stop: float | None = None,
    region: bool = False,
) -> tuple[int, Array, Array, Array, int, int, int, int]:
    """:func:`fast_run` from the joint state ``state`` on a scenario's fast path ``path``.

    It is for a caller that runs one scenario from many starts and finds its fast path once (a map).

    Raises
    ------
    IncompleteRun
        If the integrator reports the run completed before ``stop`` (or the horizon).
    """
    end = horizon if stop is None else min(stop, horizon)
    result = path.integrate(state, horizon, rtol, atol, max_steps, max_state, end, region)
    if result[0] == fastpath.COMPLETED and not reaches(float(result[1][-1]), end):
        raise IncompleteRun(
            f"the fast path reported a completed run of t in [0, {end:.6g}] s that ended at "
            f"t = {float(result[1][-1]):.6g} s: a trace that does not cover its interval (a "
            "defect of the harness)"
        )
    return result


def simulate(
    scenario: Scenario,
    *,
    rtol: float = DEFAULT_RTOL,
    atol: float = DEFAULT_ATOL,
    method: str = "fast",
    max_steps: int = STEP_BUDGET,
    max_state: float = STATE_BOUND,
    barrier_tolerance: float = 1e-6,
    compiled_rhs: bool = False,
    on_step: Callable[[float], None] | None = None,
    until: float | None = None,
    coordinates: str = "joint",
) -> Trace:
    """Simulate the closed loop of a scenario over its horizon.

    Parameters
    ----------
    scenario
        What to run.
    rtol, atol
        Relative and absolute tolerance of the local error estimate, on the state
        ``[q (rad), qdot (rad/s), theta_hat (kg)]``.
    method
        ``"fast"``: the compiled Dormand-Prince 5(4) path. Otherwise a ``scipy.integrate`` solver of
        :data:`REFERENCE_METHODS` on the ``controller`` implementation (the reference path).
    max_steps
        Budget of trial steps (fast path) or of right-hand-side evaluations (reference path).
    max_state
        A state component larger than this in magnitude ends the run as diverged (on the
        reference path, in the gap coordinates only; it stops on non-finite values too).
    barrier_tolerance
        A run that stops early with some ``|xi_i| >= 1 - barrier_tolerance`` at its last
        accepted step is reported as ``barrier reached``: the barrier, not the dynamics, stopped
        the integrator (for a design with a barrier only).
    compiled_rhs
        Reference path only: integrate the fast path's compiled right-hand side instead of the
        ``controller`` one, to measure the fast path's integrator against a scipy method alone.
    on_step
        Reference path only: called with the time of every accepted step, for progress.
    until
        Fast path only: end at the first accepted step at or past ``until`` (status
        ``completed``, with that reason). The steps are the first steps of the whole run, so a
        violation this prefix shows is one the whole run shows, at the same step.
    coordinates
        ``"joint"``: integrate the state ``[q, qdot, theta_hat]``. ``"gap"`` (reference path on
        the compiled right-hand side, designs with a barrier only): integrate ``[u, qdot,
        theta_hat]``, whose ``u`` carries the distance to the barrier with full relative
        precision (:func:`verification.fastpath._kernel.evaluate`), so that an approach closer than
        ``x`` can resolve is still followed. The trace's ``q`` is then recovered from ``u``
        (rounded), its ``gap`` and ``room`` exact.

    Returns
    -------
    Trace
        The run up to its end; ``trace.status`` says whether it reached the horizon.

    Raises
    ------
    ValueError
        For an unknown method, a tolerance outside :data:`RTOL_RANGE` / :data:`ATOL_RANGE`, or a
        non-positive budget, before anything runs.
    IncompleteRun
        If the integrator reports completion before the end of the interval (``until`` or the
        horizon): a defect of the harness, never a trace that misstates what it covers.
    """
    _check_arguments(
        scenario, rtol, atol, method, max_steps, max_state, barrier_tolerance, compiled_rhs,
        until, coordinates,
    )  # fmt: skip
    stop = scenario.horizon if until is None else min(until, scenario.horizon)
    if method == "fast":
        run = _fast_path_run(scenario, rtol, atol, max_steps, max_state, stop)
    else:
        gap = coordinates == "gap"
        run = _reference_path_run(
            scenario, method, rtol, atol, max_steps, max_state, compiled_rhs, gap, on_step
        )
    t, y, in_gap = run.t, run.y, run.in_gap
    if run.outcome is Outcome.COMPLETED and not reaches(float(t[-1]), stop):
        path = "fast path" if method == "fast" else f"reference path ({method})"
        raise IncompleteRun(
            f"the {path} reported a completed run of t in [0, {stop:.6g}] s that ended at t = "
            f"{float(t[-1]):.6g} s: a trace that does not cover its interval (a defect of the "
            "harness)"
        )
    if method != "fast" and not compiled_rhs:
        signals = _controller_signals(scenario, t, y)
    else:
        signals = _kernel_signals(scenario, t, y, in_gap)
    u = np.where(in_gap[:, None], y[:, 0:2], np.nan)
    y = np.column_stack((signals["q"], y[:, 2:]))
    kink = _kink_error(scenario, t, y, signals)
    kink[in_gap, 0:2] = _position_error_in_gap(scenario, signals, kink)[in_gap]
    local_error = np.maximum(run.local_error, kink)
    outcome, reason = _ended_as(scenario, run, signals, barrier_tolerance)
    signals = {name: _frozen(value) for name, value in signals.items()}
    return Trace(
        scenario=scenario,
        status=Status(outcome, float(t[-1]), reason),
        method=method,
        rtol=rtol,
        atol=atol,
        local_error=_frozen(local_error),
        local_error_kind=run.error_kind,
        u=_frozen(u),
        accepted=run.accepted,
        rejected=run.rejected,
        evaluations=run.evaluations,
        **signals,
    )


def _check_arguments(
    scenario: Scenario,
    rtol: float,
    atol: float,
    method: str,
    max_steps: int,
    max_state: float,
    barrier_tolerance: float,
    compiled_rhs: bool,
    until: float | None,
    coordinates: str,
) -> None:
    """Refuse, before anything runs, the arguments :func:`simulate` documents as refused."""
    check_tolerances(rtol, atol)
    if method != "fast" and method not in REFERENCE_METHODS:
        raise ValueError(f"unknown method {method!r}; use 'fast' or one of {REFERENCE_METHODS}")
    if not (max_steps > 0 and max_state > 0 and 0 < barrier_tolerance < 1):
        raise ValueError(
            f"budgets must be positive: max_steps={max_steps}, max_state={max_state}, "
            f"and 0 < barrier_tolerance < 1: {barrier_tolerance}"
        )
    if until is not None and not (method == "fast" and until > 0):
        raise ValueError(f"until must be positive and on the fast path: {until!r}, {method!r}")
    gap = coordinates == "gap"
    if coordinates not in ("joint", "gap") or (
        gap and (method == "fast" or not compiled_rhs or not design_of(scenario).has_barrier)
    ):
        raise ValueError(
            f"coordinates must be 'joint' or 'gap', and 'gap' needs a reference method on the "
            f"compiled right-hand side and a design with a barrier: {coordinates!r}, "
            f"{method!r}, compiled_rhs={compiled_rhs}, design {scenario.design!r}"
        )


@dataclass(frozen=True)
class _Run:
    """What one path integrated, before any signal is derived.

    Its accepted states (the position part in the gap coordinates on the rows ``in_gap``), their
    local errors, how the run ended, and its counts (``rejected`` is -1 where the path does not
    count them).
    """

    t: Array
    y: Array
    local_error: Array
    error_kind: str
    in_gap: NDArray[np.bool_]
    outcome: Outcome
    reason: str
    accepted: int
    rejected: int
    evaluations: int


def _fast_path_run(
    scenario: Scenario, rtol: float, atol: float, max_steps: int, max_state: float, stop: float
) -> _Run:
    """The compiled Dormand-Prince 5(4) run up to ``stop``, its status named."""
    code, t, y, local_error, accepted, rejected, evaluations, switched = fast_run(
        scenario, rtol=rtol, atol=atol, max_steps=max_steps, max_state=max_state, stop=stop
    )
    ended = "" if stop == scenario.horizon else f"the prefix up to t >= {stop:.6g} s"
    outcome, reason = {
        fastpath.COMPLETED: (Outcome.COMPLETED, ended),
        fastpath.BARRIER_REACHED: (
            Outcome.BARRIER_REACHED,
            "the step size underflowed: every smaller trial step left the barrier's domain",
        ),
        fastpath.RESOLUTION_REACHED: (Outcome.BARRIER_REACHED, _reference.RESOLUTION_REASON),
        fastpath.STEP_UNDERFLOW: (Outcome.DIVERGED, "the step size underflowed"),
        fastpath.DIVERGED: (
            Outcome.DIVERGED,
            f"the state left |y| <= max_state = {max_state:g} or turned non-finite",
        ),
        fastpath.BUDGET_EXHAUSTED: (Outcome.BUDGET_EXHAUSTED, f"{max_steps} trial steps spent"),
    }[code]
    in_gap = np.arange(len(t)) >= (switched if switched >= 0 else len(t))
    committed = _committed_error(local_error, y, rtol, atol)
    return _Run(
        t, y, committed, "committed", in_gap, outcome, reason, accepted, rejected, evaluations
    )


#: The reference path's outcomes, by the name it gives them.
_REFERENCE_OUTCOMES = {
    "completed": Outcome.COMPLETED,
    "barrier": Outcome.BARRIER_REACHED,
    "diverged": Outcome.DIVERGED,
    "budget": Outcome.BUDGET_EXHAUSTED,
}


def _reference_path_run(
    scenario: Scenario,
    method: str,
    rtol: float,
    atol: float,
    max_steps: int,
    max_state: float,
    compiled_rhs: bool,
    gap: bool,
    on_step: Callable[[float], None] | None,
) -> _Run:
    """A ``scipy.integrate`` (or the compiled DOP853) run of the closed loop.

    It runs over ``controller/`` or the compiled right-hand side; its local error is the tolerance
    allowed, not an estimate.
    """
    run = _reference.integrate(
        scenario,
        method=method,
        rtol=rtol,
        atol=atol,
        max_evaluations=max_steps,
        compiled=compiled_rhs,
        gap=gap,
        max_state=max_state if gap else np.inf,
        on_step=on_step,
    )
    t, y = run.t, run.y
    allowed = np.sqrt(y.shape[1]) * (atol + rtol * np.abs(y))
    in_gap = np.full(len(t), gap)
    outcome = _REFERENCE_OUTCOMES[run.outcome]
    return _Run(
        t, y, allowed, "allowed", in_gap, outcome, run.reason, run.accepted, -1, run.evaluations
    )


def _ended_as(
    scenario: Scenario, run: _Run, signals: dict[str, Array], barrier_tolerance: float
) -> tuple[Outcome, str]:
    """The trace's outcome and reason, from the path's.

    A divergence at the barrier is called a barrier reached, non-finite signals a divergence, and
    the last ``|xi|`` is said of any stop.
    """
    outcome, reason, in_gap = run.outcome, run.reason, run.in_gap
    last_xi = float(np.max(np.abs(signals["xi"][-1])))
    last_gap = float(np.min(signals["gap"][-1]))
    barrier = design_of(scenario).has_barrier  # without one, |xi| > 1 is no stop
    if outcome is Outcome.DIVERGED and barrier and last_gap <= barrier_tolerance:
        outcome = Outcome.BARRIER_REACHED
    # In the gap coordinates the coupling g, and tau with it, exceed the double range where the
    # barrier is closer than about 1e-308 of its limit: finite, but not representable. The
    # state, V1 and V2 stay finite there, and decide whether the run diverged.
    beyond = {"g", "tau"}
    nonfinite = [
        name
        for name, value in signals.items()
        if not np.all(np.isfinite(value[~in_gap] if name in beyond else value))
    ]
    if nonfinite and outcome is Outcome.COMPLETED:
        outcome, reason = Outcome.DIVERGED, f"non-finite values in {', '.join(nonfinite)}"
    if outcome is not Outcome.COMPLETED:
        reason += f" (max |xi| at the last accepted step: {last_xi:.9f}"
        reason += f", 1 - |xi| = {last_gap:.3g})" if in_gap[-1] else ")"
    return outcome, reason


def _committed_error(estimate: Array, y: Array, rtol: float, atol: float) -> Array:
    """Per component, the larger of its embedded estimate and its share of the step's norm.

    The error control accepts a step on the norm ``||err / scale||_rms <= 1``, ``scale = atol
    + rtol max(|y_k|, |y_k+1|)``; the estimate is meaningful as that norm, not component by
    component: where a component's fourth- and fifth-order errors nearly agree, its estimate
    is small while both are wrong. Each component is therefore credited with at least ``norm *
    scale_i``, the error it would carry if the step's committed norm were spread evenly.

    Derivation: docs/explanation/tolerances.md.
    """
    scale = atol + rtol * np.maximum(np.abs(y), np.abs(np.roll(y, 1, axis=0)))
    norm = np.sqrt(np.mean((estimate / scale) ** 2, axis=1, keepdims=True))
    out: Array = np.maximum(estimate, norm * scale)
    out[0] = 0.0
    return out


def _kink_error(scenario: Scenario, t: Array, y: Array, signals: dict[str, Array]) -> Array:
    """A bound of the local error of each step on which some ``z_i`` changes sign.

    The closed loop is only Lipschitz at ``z_i = 0``: ``k`` switches between ``k_a`` and ``k_b``
    there, so the slope of ``g_i ~ -z_i / k^2`` (31) jumps by ``|1/k_a^2 - 1/k_b^2|``, and with
    it the rate of ``qddot = M^-1 J^T f`` by ``J_i = |M^-1 J^T e_i| |1/k_a,i^2 - 1/k_b,i^2|
    |z_dot_i|`` (``alpha`` (20) is C1 there, ``alpha_dot`` and ``psi`` smooth, so ``g`` is the
    only kink). An embedded error estimate assumes a smooth field and can miss such a step's
    error by orders of magnitude. Integrating a rate whose slope jumps by ``J`` over a step of
    length ``h``, any quadrature exact for linear integrands errs by at most ``J h^2 / 2``; the
    positions integrate that error once more, ``J h^3 / 2``. Zero on every other step.

    Derivation: docs/explanation/tolerances.md.
    """
    out = np.zeros_like(y)
    z = signals["z"]
    crossing = np.flatnonzero(np.any(np.sign(z[1:]) != np.sign(z[:-1]), axis=1))
    if not crossing.size:
        return out
    robot = scenario.robot
    at = crossing  # the state at the start of each crossing step
    q = y[at, 0:2]
    reference, _ = scenario.signals_at(t[at])
    z_dot = np.abs(signals["xdot"][at] - reference.xd_dot)
    ka, kb = signals["ka"][at], signals["kb"][at]
    slope_jump = np.abs(1.0 / ka**2 - 1.0 / kb**2) * z_dot
    jac = robot.jacobian(q)
    mass = robot.mass_matrix(q)
    response = np.abs(np.linalg.solve(mass, np.swapaxes(jac, -1, -2)))  # |M^-1 J^T|
    changes = np.sign(z[at + 1]) != np.sign(z[at])
    jump = np.einsum("kij,kj->ki", response, np.where(changes, slope_jump, 0.0))
    h = (t[at + 1] - t[at])[:, None]
    out[at + 1, 2:4] = jump * h**2 / 2
    out[at + 1, 0:2] = jump * h**3 / 2
    return out


def _position_error_in_gap(scenario: Scenario, signals: dict[str, Array], error: Array) -> Array:
    """A position error of the joint angles ``q`` as one of the gap coordinates ``u``.

    ``x_i = xd_i + c_i + h_i tanh(u_i)`` moves by ``h_i (1 - tanh^2 u_i) = (k_a + z)(k_b - z) /
    h_i`` per unit of ``u_i``, and by ``J`` of a move of ``q``.
    """
    ka, kb, z = signals["ka"], signals["kb"], signals["z"]
    half = 0.5 * (ka + kb)
    with np.errstate(divide="ignore", invalid="ignore"):
        per_u = (ka + z) * (kb - z) / half
        jac = np.abs(scenario.robot.jacobian(signals["q"]))
        dx = np.einsum("kij,kj->ki", jac, np.abs(error[:, 0:2]))
        out: Array = np.where(dx > 0, dx / per_u, 0.0)
    return out


def _frozen(value: Array) -> Array:
    out = np.ascontiguousarray(value, dtype=float)
    out.flags.writeable = False
    return out


def _controller_signals(scenario: Scenario, t: Array, y: Array) -> dict[str, Array]:
    """The trace's signals computed by ``controller/`` (the reference path's own formulas)."""
    q, qdot, theta_hat = y[:, 0:2], y[:, 2:4], y[:, 4:6]
    s = evaluate(scenario, t, q, qdot, theta_hat)
    return {
        "t": t,
        "q": q,
        "qdot": qdot,
        "x": s.x,
        "xdot": s.xdot,
        "xd": s.xd,
        "z": s.z,
        "xi": s.xi,
        "ka": s.limits.k_a,
        "kb": s.limits.k_b,
        "kc": s.kc,
        "alpha": s.alpha,
        "v": s.v,
        "g": s.g,
        "theta_hat": theta_hat,
        "tau": s.tau,
        "V1": s.V1,
        "V2": s.V2,
        "gap": 1.0 - np.abs(s.xi),
        "room": s.kc - np.abs(s.x),
    }


def _kernel_signals(
    scenario: Scenario, t: Array, y: Array, in_gap: NDArray[np.bool_] | None = None
) -> dict[str, Array]:
    """The trace's signals computed by the compiled kernel (which also runs the mutants).

    They are computed at states in the joint coordinates, or in the gap coordinates on the rows
    ``in_gap``.
    """
    path = fast_path(scenario)
    t, y = np.ascontiguousarray(t), np.ascontiguousarray(y)
    in_gap = np.zeros(len(t), bool) if in_gap is None else in_gap
    rows = path.signals_along(t, y, fastpath.JOINT)
    q = y[:, 0:2].copy()
    if in_gap.any():
        gap_t, gap_y = np.ascontiguousarray(t[in_gap]), np.ascontiguousarray(y[in_gap])
        rows[in_gap] = path.signals_along(gap_t, gap_y, fastpath.GAP)
        q[in_gap] = path.joint_states(gap_t, gap_y)[:, 0:2]
    column = {name: rows[:, i] for i, name in enumerate(fastpath.SIGNALS)}
    pairs = {
        name: np.column_stack((column[f"{name}1"], column[f"{name}2"]))
        for name in (
            *("x", "xdot", "xd", "z", "xi", "ka", "kb", "kc", "alpha", "v", "tau", "g"),
            *("gap", "room"),
        )
    }
    return {
        "t": t,
        "q": q,
        "qdot": y[:, 2:4],
        **pairs,
        "theta_hat": y[:, 4:6],
        "V1": column["V1"],
        "V2": column["V2"],
    }


def with_controller_signals(trace: Trace) -> Trace:
    """The same run, its states as they are, with every signal recomputed by ``controller/``.

    A property judged on this trace reads the independent implementation's ``xi``, ``kc``,
    ``V2``, ... at the states the run visited.
    """
    y = np.column_stack((trace.q, trace.qdot, trace.theta_hat))
    signals = _controller_signals(trace.scenario, np.asarray(trace.t), y)
    changes: dict[str, Any] = {name: _frozen(value) for name, value in signals.items()}
    return replace(trace, **changes)


def position_deviation(a: Trace, b: Trace) -> float:
    """Largest distance in m between the end-effector positions of two traces of one scenario.

    The trace with more steps is interpolated (cubic Hermite in ``x`` and ``xdot``, error
    ``O(h^4)``) at the accepted steps of the other, over the time both cover.
    """
    from scipy.interpolate import CubicHermiteSpline

    coarse, fine = (a, b) if len(a.t) <= len(b.t) else (b, a)
    end = min(coarse.t[-1], fine.t[-1])
    keep = coarse.t <= end
    spline = CubicHermiteSpline(fine.t, fine.x, fine.xdot)
    return float(np.max(np.linalg.norm(spline(coarse.t[keep]) - coarse.x[keep], axis=1)))
