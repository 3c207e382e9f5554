"""The compiled DOP853 of the barrier re-check against scipy's own DOP853 on the same field."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import DOP853
from scipy.optimize import brentq

from controller import Scenario, initial_state, paper_dynamic, paper_static
from verification import _dop853, _kernel
from verification._reference import _compiled_field, gap_state


def _scipy_run(scenario: Scenario, rtol: float, atol: float) -> tuple[int, np.ndarray]:
    """scipy's DOP853 over the rescaled field until t passes the horizon: its accepted steps,
    and its state where t is the horizon (from the last step's dense output)."""
    y0 = np.concatenate(([0.0], gap_state(scenario, initial_state(scenario))))
    solver = DOP853(_compiled_field(scenario, gap=True), 0.0, y0, np.inf, rtol=rtol, atol=atol)
    steps = 0
    while solver.y[0] < scenario.horizon and solver.status == "running":
        solver.step()
        steps += 1
    dense = solver.dense_output()
    s = brentq(lambda s: dense(s)[0] - scenario.horizon, solver.t_old, solver.t, xtol=1e-15)
    return steps, dense(s)[1:]


@pytest.mark.parametrize(
    "scenario",
    [
        paper_static(law="sign-corrected", horizon=4.0),
        paper_dynamic(law="sign-corrected", horizon=4.0),
        # a bounce 1e-15 from the barrier
        paper_static(
            law="sign-corrected", initial_position=(0.14985, -0.1485), initial_velocity=(2, -2)
        ).replace(horizon=2.0),
    ],
    ids=["static", "dynamic", "bounce"],
)
def test_the_compiled_dop853_is_scipys_method(scenario: Scenario) -> None:
    """The same method, coefficients and step control: about as many steps, and the same state
    at the horizon within what both runs' local errors allow (the step sequences drift apart
    at rounding: the 3rd-order error estimate of t is a cancellation of O(1) terms whose
    rounding depends on the order of the sum, numpy's or a loop's)."""
    rtol, atol = 1e-10, 1e-12
    steps, expected = _scipy_run(scenario, rtol, atol)
    y0 = np.concatenate(([0.0], gap_state(scenario, initial_state(scenario))))
    status, ts, ys, accepted, _ = _dop853.integrate(
        y0, scenario.horizon, *_kernel.pack(scenario), rtol, atol, 10**7, 1e6
    )
    assert status == _kernel.COMPLETED and ts[-1] == scenario.horizon
    assert abs(accepted - steps) <= 0.15 * steps, (accepted, steps)
    allowed = (steps + accepted) * np.sqrt(7) * (atol + rtol * np.max(np.abs(ys), axis=0))
    assert np.all(np.abs(ys[-1] - expected) <= allowed), (ys[-1] - expected, allowed)


def test_the_tableau_is_scipys_to_the_last_bit() -> None:
    """:mod:`verification._dop853_tableau` holds scipy's coefficients (kept apart so that the
    kernel does not import ``scipy.integrate``)."""
    from scipy.integrate._ivp import dop853_coefficients as scipy_tableau

    from verification import _dop853_tableau as ours

    stages = scipy_tableau.N_STAGES
    assert stages == ours.N_STAGES
    assert np.array_equal(ours.A, scipy_tableau.A[:stages, :stages])
    assert np.array_equal(ours.B, scipy_tableau.B)
    assert np.array_equal(ours.C, scipy_tableau.C[:stages])
    assert np.array_equal(ours.E5, scipy_tableau.E5)
    assert np.array_equal(ours.E3, scipy_tableau.E3)
