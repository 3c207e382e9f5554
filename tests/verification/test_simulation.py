"""The two simulation paths against each other and against a tight implicit reference."""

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
    Robot,
    Scenario,
    paper_dynamic,
    paper_static,
)
from verification import Outcome, Trace, position_deviation, simulate

PAPER = {"static": paper_static, "dynamic": paper_dynamic}


@pytest.mark.parametrize("name", PAPER)
def test_fast_and_reference_paths_agree_on_the_paper_scenarios(name: str) -> None:
    """Within 1e-7 m over 8 s when both run at rtol = 1e-10 (measured: 6e-9 m)."""
    scenario = PAPER[name](horizon=8.0)
    fast = simulate(scenario, rtol=1e-10, atol=1e-12)
    reference = simulate(scenario, method="DOP853", rtol=1e-10, atol=1e-12)
    assert fast.status.completed and reference.status.completed
    assert position_deviation(fast, reference) < 1e-7


RANDOM = [
    Scenario(
        robot=Robot(m1=0.7, m2=2.2, l1=0.35, l2=0.28, base=(0.05, -0.33)),
        theta_hat0=(1.0, -0.4),
        initial_position=(0.03, -0.02),
        initial_velocity=(0.2, -0.1),
        elbow=-1,
        reference=Lissajous(amplitude=(0.09, 0.07), rate=(0.7, 1.3), phase=(0.2, 1.0)),
        gains=Gains(lam=0.5, Gamma=(2.0, 0.5), Kv=(3.0, 1.5), Kz=(2.0, 6.0)),
        horizon=3.0,
    ),
    Scenario(
        constraint=BreathingBox(mean=(0.16, 0.15), amplitude=(0.01, 0.005), rate=(1.0, 2.0)),
        reference=Circle(radius=0.12, rate=-0.9, phase=2.0),
        initial_position=(-0.1, 0.1),
        initial_velocity=(0.3, 0.0),
        law="sign-corrected",
        horizon=3.0,
    ),
    Scenario(
        constraint=EllipseConstraint(semi_axes=(0.18, 0.16)),
        reference=Circle(radius=0.1, rate=1.2, center=(0.01, -0.01)),
        initial_position=(0.05, 0.08),
        theta_hat0=(3.0, 0.2),
        horizon=3.0,
    ),
]


@pytest.mark.parametrize("scenario", RANDOM, ids=range(len(RANDOM)))
def test_fast_and_reference_paths_agree_on_other_scenarios(scenario: Scenario) -> None:
    fast = simulate(scenario, rtol=1e-10, atol=1e-12)
    reference = simulate(scenario, method="DOP853", rtol=1e-10, atol=1e-12)
    assert fast.status.completed and reference.status.completed
    assert position_deviation(fast, reference) < 1e-7


def tight_radau(scenario: Scenario) -> Trace:
    """Radau at rtol = 1e-10 on the compiled right-hand side: the fast path's integrator alone."""
    trace = simulate(scenario, method="Radau", rtol=1e-10, atol=1e-12, compiled_rhs=True)
    assert trace.status.completed
    return trace


WELL_CONDITIONED = [
    ("dynamic", "paper"),
    ("dynamic", "sign-corrected"),
    ("static", "sign-corrected"),
]


@pytest.mark.slow
@pytest.mark.parametrize(("name", "law"), WELL_CONDITIONED)
def test_fast_path_default_tolerance_within_2e_5_m_of_tight_radau(name: str, law: str) -> None:
    scenario = PAPER[name](law=law)
    assert position_deviation(simulate(scenario), tight_radau(scenario)) < 2e-5


@pytest.mark.slow
def test_paper_static_under_the_printed_law_is_ill_conditioned() -> None:
    """Under (28) as printed, a 1e-9 m change of x(0) grows more than 1000-fold by t = 30 s
    (measured: 3.5e3), so no integrator at rtol = 1e-8 stays within 2e-5 m of the exact
    solution; at rtol = 1e-10 the fast path does (measured: 4e-6 m)."""
    scenario = paper_static()
    base = simulate(scenario, rtol=1e-12, atol=1e-14)
    nudged = simulate(scenario.replace(initial_position=(1e-9, 0.0)), rtol=1e-12, atol=1e-14)
    assert position_deviation(base, nudged) > 1e3 * 1e-9
    assert (
        position_deviation(simulate(scenario, rtol=1e-10, atol=1e-12), tight_radau(scenario)) < 2e-5
    )


def test_trace_is_complete_finite_and_read_only() -> None:
    trace = simulate(paper_static(horizon=2.0))
    assert trace.status.completed and trace.t[-1] == 2.0
    for name in (
        "q",
        "qdot",
        "x",
        "xdot",
        "xd",
        "z",
        "xi",
        "ka",
        "kb",
        "kc",
        "alpha",
        "v",
        "theta_hat",
        "tau",
    ):
        value = getattr(trace, name)
        assert value.shape == (len(trace.t), 2), name
        assert np.all(np.isfinite(value)), name
        with pytest.raises(ValueError):
            value[0, 0] = 1.0
    assert_allclose(trace.x, trace.z + trace.xd, atol=1e-15)
    assert_allclose(trace.x[0], [0.0, 0.0], atol=1e-15)


@pytest.mark.parametrize("method", ["fast", "DOP853"])
def test_a_run_that_reaches_the_barrier_says_so(method: str) -> None:
    """Under (28) as printed with Kv = 1e-3 I, the end-effector reaches the barrier at 2.617 s."""
    trace = simulate(paper_static(gains=Gains(Kv=(1e-3, 1e-3)), horizon=4.0), method=method)
    assert trace.status.outcome is Outcome.BARRIER_REACHED
    assert trace.status.time == pytest.approx(2.6172, abs=1e-3)
    assert "max |xi|" in trace.status.reason
    assert np.all(np.isfinite(trace.x))


@pytest.mark.parametrize("method", ["fast", "DOP853"])
def test_a_spent_budget_ends_the_run(method: str) -> None:
    trace = simulate(paper_static(), method=method, max_steps=50)
    assert trace.status.outcome is Outcome.BUDGET_EXHAUSTED
    assert "50" in trace.status.reason


def test_a_state_past_max_state_is_divergence() -> None:
    trace = simulate(paper_static(initial_velocity=(0.5, 0.0)), max_state=0.5)
    assert trace.status.outcome is Outcome.DIVERGED
    assert trace.status.time < 30.0


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"method": "euler"}, "unknown method"),
        ({"rtol": 0.0}, r"rtol = 0.0 is outside \[1e-13, 0.01\]"),
        ({"rtol": 1.0}, "rtol = 1.0 is outside"),
        ({"rtol": 1e-20}, "rtol = 1e-20 is outside"),
        ({"atol": -1.0}, "atol = -1.0 is outside"),
        ({"max_steps": 0}, "max_steps=0"),
    ],
)
def test_bad_solver_settings_are_refused(kwargs: dict, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        simulate(paper_static(), **kwargs)
