"""The compiled DOP853 of the barrier re-check against scipy's own DOP853 on the same field."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import DOP853
from scipy.optimize import brentq

from controller import Scenario, initial_state, paper_dynamic, paper_static
from verification.fastpath import _dop853, _kernel
from verification.simulation import compiled_field, gap_state


def _scipy_run(scenario: Scenario, rtol: float, atol: float) -> tuple[int, np.ndarray]:
    """scipy's DOP853 over the rescaled field until t passes the horizon: its accepted steps,
    and its state where t is the horizon (from the last step's dense output)."""
    y0 = np.concatenate(([0.0], gap_state(scenario, initial_state(scenario))))
    solver = DOP853(compiled_field(scenario, gap=True), 0.0, y0, np.inf, rtol=rtol, atol=atol)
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
    """:mod:`verification.fastpath._dop853_tableau` holds scipy's coefficients (kept apart so that
    the kernel does not import ``scipy.integrate``)."""
    from scipy.integrate._ivp import dop853_coefficients as scipy_tableau

    from verification.fastpath import _dop853_tableau as ours

    stages = scipy_tableau.N_STAGES
    assert stages == ours.N_STAGES
    assert np.array_equal(ours.A, scipy_tableau.A[:stages, :stages])
    assert np.array_equal(ours.B, scipy_tableau.B)
    assert np.array_equal(ours.C, scipy_tableau.C[:stages])
    assert np.array_equal(ours.E5, scipy_tableau.E5)
    assert np.array_equal(ours.E3, scipy_tableau.E3)


def test_the_quintic_hermite_interpolant_is_exact_for_quintics() -> None:
    """:func:`_dop853.hermite5` from the values and first two derivatives at a step's ends
    reproduces a polynomial of degree 5 (here random ones, on steps of three sizes) to the
    rounding of its terms, and misses ``sin(w t)`` by at most ``(w h)^6 / 46080``."""
    rng = np.random.default_rng(7)
    for h in (1e-3, 0.1, 2.0):
        for _ in range(20):
            p = np.polynomial.Polynomial(rng.normal(size=6))
            d, a = p.deriv(), p.deriv(2)
            t0 = float(rng.normal())
            for theta in (0.0, 0.2, 0.5, 0.77, 1.0):
                got = _dop853.hermite5(
                    p(t0), d(t0), a(t0), p(t0 + h), d(t0 + h), a(t0 + h), h, theta
                )
                size = np.abs(p.coef) @ np.abs(t0 + theta * h) ** np.arange(6)
                assert abs(got - p(t0 + theta * h)) <= 64 * np.finfo(float).eps * max(size, 1.0)
    w = 100.0
    for h in (0.003, 0.01, 0.03):
        for theta in np.linspace(0.0, 1.0, 11):
            got = _dop853.hermite5(
                np.sin(0.0), w, 0.0, np.sin(w * h), w * np.cos(w * h), -w * w * np.sin(w * h), h,
                theta,
            )  # fmt: skip
            assert abs(got - np.sin(w * theta * h)) <= (w * h) ** 6 / 46080 + 1e-15


def _box_scenario() -> Scenario:
    """The constant barrier on paper-static, at rest at ``xd(0)``: a smooth field."""
    base = paper_static(law="sign-corrected", initial_velocity=(0.0, 0.0))
    xd = base.reference.sample(np.array([0.0])).xd[0]
    return base.replace(design="constant-barrier", initial_position=(float(xd[0]), float(xd[1])))


def test_the_points_inside_a_step_see_what_its_ends_do_not() -> None:
    """Two ends inside the region whose velocities carry ``q`` out of it and back between them:
    :func:`_dop853._inside_between` finds the excursion (checked against the forward
    kinematics of the interpolant written out here), and without points inside (``between =
    0``) nothing is judged between the ends."""
    scenario = _box_scenario()
    packed = _kernel.pack(scenario)
    robot = scenario.robot
    kc = scenario.signals_at(np.array([0.0]))[1].kc[0]
    edge = np.array([kc[0] - 1e-4, 0.0])  # 0.1 mm inside the right edge
    q = robot.inverse_kinematics(edge, scenario.elbow)
    jacobian = robot.jacobian(q)
    outward = np.linalg.solve(jacobian, np.array([1.0, 0.0]))  # joint rates moving x1 out
    y = np.concatenate((q, np.zeros(2), np.asarray(scenario.theta_hat0, float)))
    h, speed = 0.01, 0.2  # a bulge of ~ speed h / 8 = 0.25 mm at mid-step
    f0 = np.concatenate((speed * outward, np.zeros(4)))
    f1 = np.concatenate((-speed * outward, np.zeros(4)))
    middle = [_dop853.hermite5(y[i], f0[i], 0.0, y[i], f1[i], 0.0, h, 0.5) for i in range(2)]
    x_middle = robot.forward_kinematics(np.array(middle))
    assert abs(x_middle[0]) > kc[0], "the planted step does not leave the region between its ends"
    ends = np.zeros(1), y.reshape(1, -1)
    room = np.empty(1), np.empty((1, y.size))
    assert _kernel.inside_region_along(*ends, *packed)
    assert not _dop853._inside_between(0.0, h, y, f0, y, f1, *packed, 3, *room)
    assert _dop853._inside_between(0.0, h, y, f0, y, f1, *packed, 0, *room)
    # Slow enough not to reach the edge: inside everywhere.
    assert _dop853._inside_between(0.0, h, y, 0.1 * f0, y, 0.1 * f1, *packed, 3, *room)


@pytest.mark.parametrize(
    "scenario",
    [_box_scenario().replace(horizon=3.0), paper_dynamic(law="sign-corrected", horizon=3.0)],
    ids=["constant-barrier", "paper-design"],
)
def test_the_maps_dop853_is_scipys_method_where_the_field_is_smooth(scenario: Scenario) -> None:
    """:func:`_dop853.keeps_region` steps a smooth field (constant limits) with scipy's DOP853
    in the joint coordinates: about as many steps, and the same state at the horizon within
    what both runs' local errors allow, as in the re-check's test above; a kinked field (the
    paper's design) it leaves to the 5(4) pair, and so a planted mutation."""
    rtol, atol = 1e-10, 1e-12
    params, reference, kind, constraint = _kernel.pack(scenario)
    y0 = initial_state(scenario)
    args = (rtol, atol, 10**7, 1e6, _dop853.BETWEEN)
    status, accepted, _, _, y = _dop853.keeps_region(
        y0, scenario.horizon, params, reference, kind, constraint, *args
    )
    if scenario.design == "tv-asymmetric-blf":
        assert status == _dop853.NOT_SMOOTH
        return
    assert status == _kernel.COMPLETED
    solver = DOP853(compiled_field(scenario), 0.0, y0, scenario.horizon, rtol=rtol, atol=atol)
    steps, largest = 0, np.abs(y0)
    while solver.status == "running":
        solver.step()
        steps += 1
        largest = np.maximum(largest, np.abs(solver.y))
    assert abs(accepted - steps) <= 0.15 * steps, (accepted, steps)
    allowed = (steps + accepted) * np.sqrt(6) * (atol + rtol * largest)
    assert np.all(np.abs(y - solver.y) <= allowed), (y - solver.y, allowed)
    mutated = params.copy()
    mutated[_kernel.MUTATION_SLOT] = 1.0
    planted = _dop853.keeps_region(
        y0, scenario.horizon, mutated, reference, kind, constraint, *args
    )
    assert planted[0] == _dop853.NOT_SMOOTH
    # A torque limit the law may exceed is a kink too: left to the 5(4) pair.
    limited, *packed = _kernel.pack(scenario.replace(torque_limit=(50.0, 50.0)))
    found = _dop853.keeps_region(y0, scenario.horizon, limited, *packed, *args)
    assert found[0] == _dop853.NOT_SMOOTH
