"""The reference path: ``scipy.integrate.solve_ivp`` on the closed loop of ``controller/``."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import partial

import numpy as np
from numpy.typing import NDArray
from scipy.integrate import solve_ivp

from controller import Scenario, initial_state, vector_field
from verification import _kernel

Array = NDArray[np.float64]


class _BudgetSpent(Exception):
    pass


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
) -> ReferenceRun:
    """Integrate with ``solve_ivp`` and keep every accepted step.

    With ``compiled``, the right-hand side is the fast path's kernel instead of ``controller``:
    a quick tight reference for the fast path's integrator alone.

    The right-hand side is ``nan`` outside the barrier's domain, which makes the solver reject
    the trial step (its error estimate is not finite) and cut the step size. The outcome is
    ``completed``, ``barrier`` (the solver gave up with the last trial outside the domain),
    ``diverged`` or ``budget``.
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
    try:
        sol = solve_ivp(fun, (0.0, scenario.horizon), y0, method=method, rtol=rtol, atol=atol)
    except _BudgetSpent:
        return ReferenceRun(
            np.zeros(1),
            y0[None, :],
            "budget",
            f"{max_evaluations} evaluations spent",
            evaluations,
            0,
        )
    t, y = sol.t, sol.y.T
    finite = np.all(np.isfinite(y), axis=1)
    t, y = t[finite], y[finite]
    if sol.status == 0 and finite.all():
        outcome, reason = "completed", ""
    elif outside_last:
        outcome, reason = "barrier", f"solver stopped at the barrier: {sol.message}"
    else:
        outcome, reason = "diverged", f"solver stopped: {sol.message}"
    return ReferenceRun(t, y, outcome, reason, evaluations, len(sol.t) - 1)
