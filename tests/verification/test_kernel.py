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
        y0, 1.0, params, reference, kind, constraint, 1e-8, 1e-10, 1000, 1e6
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
