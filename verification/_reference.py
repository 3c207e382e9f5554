"""The reference path: a ``scipy.integrate`` solver stepped over ``controller/``'s closed loop."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import partial

import numpy as np
from numpy.typing import NDArray
from scipy.integrate import BDF, DOP853, LSODA, RK45, OdeSolver, Radau

from controller import Scenario, initial_state, vector_field
from verification import _kernel

Array = NDArray[np.float64]


class _BudgetSpent(Exception):
    pass


#: The ``scipy.integrate`` solvers the reference path steps through.
SOLVERS: dict[str, type[OdeSolver]] = {
    "DOP853": DOP853,
    "Radau": Radau,
    "RK45": RK45,
    "BDF": BDF,
    "LSODA": LSODA,
}


@dataclass(frozen=True)
class ReferenceRun:
    """Raw outcome of a reference run, before the signals are derived."""

    t: Array
    y: Array
    outcome: str
    reason: str
    evaluations: int
    accepted: int


def _compiled_field(scenario: Scenario) -> Callable[[float, Array], Array]:
    params, reference, kind, constraint = _kernel.pack(scenario)

    def field(t: float, y: Array) -> Array:
        dy = np.empty(6)
        if _kernel.rhs(t, y, params, reference, kind, constraint, dy) != _kernel._OK:
            dy[:] = np.nan
        return dy

    return field


def integrate(
    scenario: Scenario,
    *,
    method: str,
    rtol: float,
    atol: float,
    max_evaluations: int,
    compiled: bool = False,
    on_step: Callable[[float], None] | None = None,
) -> ReferenceRun:
    """Step a ``scipy.integrate`` solver over the horizon and keep every accepted step.

    With ``compiled``, the right-hand side is the fast path's kernel instead of ``controller``:
    a quick tight reference for the fast path's integrator alone. ``on_step`` is called with
    the time of every accepted step (for progress).

    The right-hand side is ``nan`` outside the barrier's domain, which makes the solver reject
    the trial step (its error estimate is not finite) and cut the step size. The outcome is
    ``completed``, ``barrier`` (the solver gave up with the last trial outside the domain),
    ``diverged`` or ``budget``; in every case the steps accepted until then are kept.
    """
    evaluations = 0
    outside_last = False
    field = _compiled_field(scenario) if compiled else partial(vector_field, scenario)

    def fun(t: float, y: Array) -> Array:
        nonlocal evaluations, outside_last
        evaluations += 1
        if evaluations > max_evaluations:
            raise _BudgetSpent
        dy = field(t, y)
        outside_last = bool(np.isnan(dy).any())
        return dy

    y0 = initial_state(scenario)
    times, states = [0.0], [y0]
    solver = SOLVERS[method](fun, 0.0, y0, scenario.horizon, rtol=rtol, atol=atol)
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
            times.append(float(solver.t))
            states.append(np.array(solver.y))
            if on_step is not None:
                on_step(float(solver.t))
    except _BudgetSpent:
        outcome = "budget"
        reason = f"{max_evaluations} evaluations spent (reached t = {times[-1]:.6g} s)"
    return ReferenceRun(
        np.asarray(times), np.asarray(states), outcome, reason, evaluations, len(times) - 1
    )
