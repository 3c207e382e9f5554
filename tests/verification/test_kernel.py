"""The compiled kernel against the controller/ implementation, state by state."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from controller import (
    BreathingBox,
    Circle,
    EllipseConstraint,
    Gains,
    Lissajous,
    Reference,
    ReferenceSample,
    Robot,
    Scenario,
    initial_state,
    paper_dynamic,
    paper_static,
    vector_field,
)
from verification import _kernel, simulate

SCENARIOS = [
    Scenario(),
    Scenario(constraint=EllipseConstraint()),
    Scenario(law="sign-corrected", constraint=BreathingBox(amplitude=(0.005, 0.008))),
    Scenario(
        robot=Robot(m1=0.7, m2=2.2, l1=0.35, l2=0.28, base=(0.05, -0.33)),
        theta_hat0=(1.0, -0.4),
        initial_position=(0.03, -0.02),
        initial_velocity=(0.2, -0.1),
        elbow=-1,
        reference=Lissajous(amplitude=(0.09, 0.07), rate=(0.7, 1.3), phase=(0.2, 1.0)),
        gains=Gains(lam=0.5, Gamma=(2.0, 0.5), Kv=(3.0, 1.5), Kz=(2.0, 6.0)),
    ),
    Scenario(reference=Circle(radius=0.1, rate=-0.8, phase=1.0, center=(0.01, 0.02))),
]


def states_inside(scenario: Scenario, rng: np.random.Generator, count: int) -> list:
    """Random ``(t, state)`` pairs whose end-effector lies strictly inside the barriers."""
    robot = scenario.robot
    out = []
    while len(out) < count:
        t = rng.uniform(0, scenario.horizon)
        reference, limits = scenario.signals_at(np.array(t))
        fraction = rng.uniform(-0.98, 0.98, 2)
        ka, kb = limits.kc + reference.xd, limits.kc - reference.xd
        x = reference.xd + np.where(fraction > 0, fraction * kb, fraction * ka)
        q = robot.inverse_kinematics(x, scenario.elbow)
        state = np.concatenate((q, rng.normal(0, 1.0, 2), rng.normal(0, 2.0, 2)))
        out.append((t, state))
    return out


@pytest.mark.parametrize("scenario", SCENARIOS, ids=range(len(SCENARIOS)))
def test_kernel_rhs_equals_controller_vector_field(
    scenario: Scenario, rng: np.random.Generator
) -> None:
    params, reference, kind, constraint = _kernel.pack(scenario)
    dy = np.empty(6)
    for t, state in states_inside(scenario, rng, 100):
        assert _kernel.rhs(t, state, params, reference, kind, constraint, dy) == _kernel._OK
        expected = vector_field(scenario, t, state)
        assert_allclose(dy, expected, rtol=1e-9, atol=1e-9 * np.abs(expected).max())


def test_kernel_rhs_refuses_states_outside_the_barrier() -> None:
    scenario = Scenario()
    params, reference, kind, constraint = _kernel.pack(scenario)
    q = scenario.robot.inverse_kinematics(np.array([0.1502, 0.0]), 1)  # past kc1 = 0.15
    dy = np.empty(6)
    state = np.concatenate((q, np.zeros(4)))
    assert _kernel.rhs(0.0, state, params, reference, kind, constraint, dy) == _kernel._OUTSIDE
    assert np.isnan(vector_field(scenario, 0.0, state)).all()


def test_kernel_starting_outside_the_barrier_reports_it() -> None:
    scenario = Scenario()
    params, reference, kind, constraint = _kernel.pack(scenario)
    y0 = initial_state(scenario)
    y0[:2] = scenario.robot.inverse_kinematics(np.array([0.1502, 0.0]), 1)
    status, t, *_ = _kernel.integrate(
        y0, 1.0, params, reference, kind, constraint, 1e-8, 1e-10, 1000, 1e6, 1.0
    )
    assert status == _kernel.BARRIER_REACHED
    assert t.tolist() == [0.0]


def test_pack_refuses_unknown_shapes() -> None:
    class Still(Reference):
        def sample(self, t):  # type: ignore[no-untyped-def]
            zero = np.zeros((*np.shape(t), 2))
            return ReferenceSample(zero, zero, zero)

        def speed_bound(self):  # type: ignore[no-untyped-def]
            return np.zeros(2)

        def acceleration_bound(self):  # type: ignore[no-untyped-def]
            return np.zeros(2)

        def max_rate(self) -> float:
            return 0.0

    with pytest.raises(TypeError, match="no kernel for reference Still"):
        _kernel.pack(Scenario(reference=Still(), initial_position=(0.01, 0.0)))


@pytest.mark.parametrize("scenario", SCENARIOS, ids=range(len(SCENARIOS)))
def test_kernel_signals_equal_controller_signals(scenario: Scenario) -> None:
    from verification.simulation import _controller_signals, _kernel_signals

    trace = simulate(scenario.replace(horizon=3.0))
    y = np.column_stack((trace.q, trace.qdot, trace.theta_hat))
    ours, theirs = _kernel_signals(scenario, trace.t, y), _controller_signals(scenario, trace.t, y)
    assert ours.keys() == theirs.keys()
    for name in ours:
        scale = max(np.abs(theirs[name]).max(), 1e-12)
        assert_allclose(ours[name], theirs[name], rtol=1e-9, atol=1e-10 * scale, err_msg=name)


def test_v2_step_tolerance_never_reads_a_row_nothing_wrote() -> None:
    """A state outside the barrier's domain has no V2: ``nan``, whatever came before it."""
    scenario = Scenario(law="sign-corrected")
    robot = scenario.robot
    inside = initial_state(scenario)
    outside = inside.copy()
    outside[:2] = robot.inverse_kinematics(np.array([0.16, 0.0]), 1)  # past kc = 0.15
    other = inside.copy()
    other[2:4] = (0.3, -0.2)
    errors = np.full((2, 6), 1e-9)
    packed = _kernel.pack(scenario)
    results = [
        _kernel.v2_step_tolerance(np.array([0.0, 1.0]), np.array([first, outside]), *packed, errors)
        for first in (inside, other)
    ]
    for tolerance in results:
        assert np.isfinite(tolerance[0]) and np.isnan(tolerance[1]), tolerance


def test_a_step_across_z_equal_zero_gets_the_kink_bound() -> None:
    """Where ``z_i`` changes sign the embedded estimate misses the error (the field has a kink).

    The bound must cover the true local error of such a step, measured against DOP853 at
    rtol = 1e-13 from the step's start.
    """
    from scipy.integrate import solve_ivp

    scenario = Scenario(law="sign-corrected", horizon=3.0)
    trace = simulate(scenario)
    packed = _kernel.pack(scenario)
    y = np.column_stack((trace.q, trace.qdot, trace.theta_hat))
    crossing = np.flatnonzero(np.any(np.sign(trace.z[1:]) != np.sign(trace.z[:-1]), axis=1))
    assert crossing.size, "no crossing of z = 0 in the run: the test proves nothing"

    def field(t: float, state: np.ndarray) -> np.ndarray:
        dy = np.empty(6)
        _kernel.rhs(t, np.ascontiguousarray(state), *packed, dy)
        return dy

    for k in crossing[:10]:
        exact = solve_ivp(field, trace.t[k : k + 2], y[k], method="DOP853", rtol=1e-13, atol=1e-16)
        error = np.abs(y[k + 1] - exact.y[:, -1])
        bound = trace.local_error[k + 1]
        reference_error = 1e-13 * np.abs(y[k + 1]) + 1e-16  # what the DOP853 run allows itself
        assert np.all(error <= bound + reference_error), (k, error, bound)


@pytest.mark.parametrize(
    "scenario",
    [
        paper_static(law="sign-corrected", horizon=6.0),
        paper_dynamic(law="paper", horizon=6.0),
        paper_static(theta_hat0=(3.0, -1.0), gains=Gains(Gamma=(0.01, 0.01)), horizon=6.0),
    ],
    ids=["static-corrected", "dynamic-printed", "far-estimate-slow-adaptation"],
)
def test_v2_step_tolerance_equals_finite_differences_along_every_component(
    scenario: Scenario,
) -> None:
    """The exact gradients along qdot and theta_hat (kinetic and adaptive parts of V2) give
    the tolerance that forward differences of V2 along all six components give."""
    trace = simulate(scenario)
    t = np.ascontiguousarray(trace.t)
    y = np.column_stack((trace.q, trace.qdot, trace.theta_hat))
    packed = _kernel.pack(scenario)
    column = _kernel.SIGNALS.index("V2")
    centre = _kernel.signals_along(t, y, *packed)[:, column]
    expected = np.zeros(len(t))
    for i in range(6):
        h = 1e-7 * np.maximum(1.0, np.abs(y[:, i]))
        moved = y.copy()
        moved[:, i] += h
        value = _kernel.signals_along(t, moved, *packed)[:, column]
        expected += np.abs((value - centre) / h) * trace.local_error[:, i]
    found = _kernel.v2_step_tolerance(t, y, *packed, np.ascontiguousarray(trace.local_error))
    judged = expected > 0
    assert judged.sum() > 100
    # Forward differences err by h |V2''| / 2: 1e-7 relative steps, a few 1e-4 at most.
    assert_allclose(found[judged], expected[judged], rtol=1e-3)
