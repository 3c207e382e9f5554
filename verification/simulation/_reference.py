"""The reference path: a ``scipy.integrate`` solver stepping ``controller/``'s closed loop."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import partial
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from controller import Scenario, initial_state, vector_field
from verification import fastpath
from verification.fastpath import fast_path

if TYPE_CHECKING:
    from scipy.integrate import OdeSolver

Array = NDArray[np.float64]


class _BudgetSpent(Exception):
    pass


#: Why a run stopped that came closer to the barrier than its coordinates resolve.
RESOLUTION_REASON = (
    "the run came closer to the barrier than its coordinates resolve (1 - |xi| below the "
    "smallest normal double, where the design's shape takes it): it stopped at its last "
    "accepted state"
)

#: The ``scipy.integrate`` solvers the reference path steps through.
SOLVERS = ("DOP853", "Radau", "RK45", "BDF", "LSODA")


def _solver(method: str) -> type[OdeSolver]:
    """``scipy.integrate``'s solver class ``method``, imported on first use (it is slow to import).

    The barrier re-check's DOP853 in the gap coordinates is the compiled one and needs none of it.
    """
    import scipy.integrate

    solver: type[OdeSolver] = getattr(scipy.integrate, method)
    return solver


@dataclass(frozen=True)
class ReferenceRun:
    """Raw outcome of a reference run, before the signals are derived."""

    t: Array
    y: Array
    outcome: str
    reason: str
    evaluations: int
    accepted: int


def compiled_field(scenario: Scenario, gap: bool = False) -> Callable[[float, Array], Array]:
    """The kernel's field, ``nan`` outside the barrier's domain.

    The field is against ``t`` in the joint coordinates, or against the rescaled time ``s`` in the
    gap coordinates, on ``[t, u, qdot, theta_hat]``
    (:func:`verification.fastpath._kernel.rescaled`).
    """
    path = fast_path(scenario)

    def field(t: float, y: Array) -> Array:
        dy = np.empty(6)
        if path.rhs(t, y, dy) != fastpath.OK:
            dy[:] = np.nan
        return dy

    def rescaled(s: float, y: Array) -> Array:
        dy = np.empty(7)
        if path.rescaled(y, dy) != fastpath.OK:
            dy[:] = np.nan
        return dy

    return rescaled if gap else field


def gap_state(scenario: Scenario, y: Array) -> Array:
    """The initial state ``[q, qdot, theta_hat]`` in the gap coordinates.

    That is ``[u, qdot, theta_hat]``, the gap coordinates of
    :func:`verification.fastpath._kernel.evaluate`: ``u_i = atanh((z_i - c_i) / h_i)``.
    """
    from controller.designs import design_of

    t = np.array([0.0])
    reference, constraint = scenario.signals_at(t)
    limits = design_of(scenario).limits(scenario, constraint, reference)
    z = np.asarray(scenario.initial_position, float) - reference.xd[0]
    centre = 0.5 * (limits.k_b[0] - limits.k_a[0])
    half = 0.5 * (limits.k_a[0] + limits.k_b[0])
    out = np.array(y, dtype=float)
    out[0:2] = np.arctanh((z - centre) / half)
    return out


def integrate(
    scenario: Scenario,
    *,
    method: str,
    rtol: float,
    atol: float,
    max_evaluations: int,
    compiled: bool = False,
    gap: bool = False,
    max_state: float = np.inf,
    on_step: Callable[[float], None] | None = None,
) -> ReferenceRun:
    """Step a ``scipy.integrate`` solver over the horizon and keep every accepted step.

    With ``compiled``, the right-hand side is the fast path's kernel instead of ``controller``:
    a quick tight reference for the fast path's integrator alone; with ``gap`` too, the kernel
    in the gap coordinates (states ``[u, qdot, theta_hat]``, see
    :func:`verification.fastpath._kernel.evaluate`). ``on_step`` is called with the time of every
    accepted step (for progress). DOP853 in the gap coordinates is the compiled one of
    :mod:`verification.fastpath._dop853` (the same method, scipy's coefficients and step control),
    which reports no progress; it is compiled for speed (docs/explanation/performance.md).

    The right-hand side is ``nan`` outside the barrier's domain, which makes the solver reject
    the trial step (its error estimate is not finite) and cut the step size. The outcome is
    ``completed``, ``barrier`` (the solver gave up with the last trial outside the domain),
    ``diverged`` (it gave up otherwise, or a state component passed ``max_state`` in
    magnitude) or ``budget``; in every case the steps accepted until then are kept.
    """
    evaluations = 0
    outside_last = False
    if gap and not compiled:
        raise ValueError("the gap coordinates exist on the compiled right-hand side only")
    if gap and method == "DOP853":
        return _compiled_dop853(scenario, rtol, atol, max_evaluations, max_state)
    field = compiled_field(scenario, gap) if compiled else partial(vector_field, scenario)

    def fun(t: float, y: Array) -> Array:
        nonlocal evaluations, outside_last
        evaluations += 1
        if evaluations > max_evaluations:
            raise _BudgetSpent
        dy = field(t, y)
        outside_last = bool(np.isnan(dy).any())
        return dy

    y0 = initial_state(scenario)
    horizon = scenario.horizon
    if gap:
        # Against s, with t the first component: the run ends where t reaches the horizon.
        y0 = np.concatenate(([0.0], gap_state(scenario, y0)))
        solver = _solver(method)(fun, 0.0, y0, np.inf, rtol=rtol, atol=atol)
    else:
        solver = _solver(method)(fun, 0.0, y0, horizon, rtol=rtol, atol=atol)
    times, states = [0.0], [y0[1:] if gap else y0]
    outcome, reason = "completed", ""
    try:
        while solver.status == "running":
            message = solver.step()
            if solver.status == "failed" or not np.all(np.isfinite(solver.y)):
                if outside_last:
                    outcome, reason = "barrier", f"solver stopped at the barrier: {message}"
                else:
                    outcome, reason = "diverged", f"solver stopped: {message}"
                break
            y = np.array(solver.y)
            if gap and y[0] >= horizon:
                y = _at_horizon(solver, horizon)
                solver.status = "finished"
            times.append(float(y[0]) if gap else float(solver.t))
            states.append(y[1:] if gap else y)
            if on_step is not None:
                on_step(times[-1])
            if np.max(np.abs(states[-1])) > max_state:
                outcome = "diverged"
                reason = f"the state left |y| <= max_state = {max_state:g}"
                break
    except _BudgetSpent:
        outcome = "budget"
        reason = f"{max_evaluations} evaluations spent (reached t = {times[-1]:.6g} s)"
    return ReferenceRun(
        np.asarray(times), np.asarray(states), outcome, reason, evaluations, len(times) - 1
    )


def _at_horizon(solver: OdeSolver, horizon: float) -> Array:
    """The state ``[t, ...]`` of the last step of a run against ``s`` where ``t = horizon``.

    It comes from the step's dense output (``t`` is monotone in ``s``: bisection, to ``t``'s
    spacing).
    """
    dense = solver.dense_output()
    low, high = float(solver.t_old), float(solver.t)
    for _ in range(200):
        middle = 0.5 * (low + high)
        if not low < middle < high:
            break
        if dense(middle)[0] < horizon:
            low = middle
        else:
            high = middle
    out: Array = dense(high)
    out[0] = horizon
    return out


def _compiled_dop853(
    scenario: Scenario, rtol: float, atol: float, max_evaluations: int, max_state: float
) -> ReferenceRun:
    """The fast path's compiled DOP853 run from the scenario's initial state.

    This is the run of :meth:`~verification.fastpath.FastPath.recheck`.
    """
    y0 = np.concatenate(([0.0], gap_state(scenario, initial_state(scenario))))
    code, t, y, accepted, evaluations = fast_path(scenario).recheck(
        y0, scenario.horizon, rtol, atol, max_evaluations, max_state
    )
    outcome, reason = {
        fastpath.COMPLETED: ("completed", ""),
        fastpath.STEP_UNDERFLOW: ("diverged", "the step fell below ten spacings of the time s"),
        fastpath.RESOLUTION_REACHED: ("barrier", RESOLUTION_REASON),
        fastpath.DIVERGED: ("diverged", f"the state left |y| <= max_state = {max_state:g}"),
        fastpath.BUDGET_EXHAUSTED: (
            "budget",
            f"{max_evaluations} evaluations spent (reached t = {t[-1]:.6g} s)",
        ),
    }[code]
    return ReferenceRun(t, y, outcome, reason, evaluations, accepted)
