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
    StaticBox,
    paper_dynamic,
    paper_static,
)
from controller.designs import DESIGNS
from verification import Outcome, Trace, position_deviation, simulate

PAPER = {"static": paper_static, "dynamic": paper_dynamic}


@pytest.mark.slow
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


def at_constant_limits(scenario: Scenario, design: str, offset: tuple[float, float]) -> Scenario:
    """``scenario`` under a design with constant limits, started at rest ``offset`` from
    ``xd(0)`` (inside its limits): a field without kinks, whose steps the fast path does not
    cut at ``z_i = 0``."""
    centre, _ = DESIGNS[design].start_box(scenario)
    start = (float(centre[0] + offset[0]), float(centre[1] + offset[1]))
    return scenario.replace(design=design, initial_position=start, initial_velocity=(0.0, 0.0))


RANDOM += [
    at_constant_limits(
        paper_static(law="sign-corrected", horizon=3.0), "constant-barrier", (5e-3, -4e-3)
    ),
    at_constant_limits(paper_dynamic(horizon=3.0), "quadratic", (0.05, 0.02)),
    # Torque limits the law exceeds (8 % of the steps on paper-static): the cut is a kink of
    # the field the fast path does not locate, as scipy's solvers do not.
    paper_static(law="sign-corrected", horizon=3.0, torque_limit=(5.0, 3.0)),
    paper_dynamic(horizon=3.0, torque_limit=(1.0, 0.5)),
]


@pytest.mark.parametrize("scenario", RANDOM, ids=range(len(RANDOM)))
def test_fast_and_reference_paths_agree_on_other_scenarios(scenario: Scenario) -> None:
    """Both paths at rtol = 1e-10 within 1e-7 m of DOP853 at rtol = 1e-13 on the compiled
    right-hand side, and so within 2e-7 m of each other.

    The comparison is through the tight run: :func:`position_deviation` interpolates the trace
    with more steps (cubic Hermite, error ``h^4 |d4x/dt4| / 384``), and the reference's steps
    at rtol = 1e-10 can be too long for it (~3 ms against the constant barrier's 100 rad/s
    mode: ``(h w)^4 / 384 ~ 2e-5`` of its amplitude; 2.3e-7 m measured between two such runs).
    """
    fast = simulate(scenario, rtol=1e-10, atol=1e-12)
    reference = simulate(scenario, method="DOP853", rtol=1e-10, atol=1e-12)
    tight = simulate(scenario, method="DOP853", rtol=1e-13, atol=1e-15, compiled_rhs=True)
    assert fast.status.completed and reference.status.completed and tight.status.completed
    assert position_deviation(fast, tight) < 1e-7
    assert position_deviation(reference, tight) < 1e-7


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


def restarted(trace: Trace, k: int, **changes: float) -> Scenario:
    """The closed loop restarted from its state at step ``k``: the circle's phase advanced by
    ``rate t_k`` (the box and the limits (41) depend on time through ``xd`` alone), the
    end-effector where it was, plus ``changes`` to position, velocity or estimate."""
    scenario = trace.scenario
    reference = scenario.reference
    assert isinstance(reference, Circle) and isinstance(
        scenario.constraint, StaticBox | EllipseConstraint
    )
    shifted = Circle(
        reference.radius,
        reference.rate,
        reference.phase + reference.rate * trace.t[k],
        reference.center,
    )
    x, xdot, estimate = trace.x[k].copy(), trace.xdot[k].copy(), trace.theta_hat[k].copy()
    x[0] += changes.get("x1", 0.0)
    x[1] += changes.get("x2", 0.0)
    xdot[0] += changes.get("v1", 0.0)
    xdot[1] += changes.get("v2", 0.0)
    estimate[0] += changes.get("m1", 0.0)
    estimate[1] += changes.get("m2", 0.0)
    return scenario.replace(
        reference=shifted,
        initial_position=(float(x[0]), float(x[1])),
        initial_velocity=(float(xdot[0]), float(xdot[1])),
        theta_hat0=(float(estimate[0]), float(estimate[1])),
        elbow=1 if trace.q[k, 1] > 0 else -1,
        horizon=float(scenario.horizon - trace.t[k]),
    )


def global_error_bound(trace: Trace) -> float:
    """A bound, in m, of the end-effector error the fast path's local errors can add up to.

    A one-step method's global error is at most the sum over steps of each local error times
    the closed loop's amplification of a perturbation from that step to the end. The
    amplification is measured: the loop restarted from its state at a quarter, half and
    three quarters of the horizon and at 0, nudged by 1e-9 in each position (m), velocity (m/s)
    and estimate (kg); the largest later deviation per unit nudge, for each kind, is ``A``.
    The local errors of each step (``Trace.local_error``, in joint space) are carried into
    task space by ``|J| <= l1 + l2`` (and ``|J_dot| <= (l1 + l2) |qdot|`` for the velocity).
    """
    scenario = trace.scenario
    nudge = 1e-9
    gains = {"x": 0.0, "v": 0.0, "m": 0.0}
    for k in np.searchsorted(trace.t, np.array([0.0, 0.25, 0.5, 0.75]) * scenario.horizon):
        base = simulate(restarted(trace, int(k)), rtol=1e-12, atol=1e-14)
        for kind in gains:
            for axis in ("1", "2"):
                nudged = simulate(
                    restarted(trace, int(k), **{kind + axis: nudge}), rtol=1e-12, atol=1e-14
                )
                gains[kind] = max(gains[kind], position_deviation(base, nudged) / nudge)
    reach = scenario.robot.l1 + scenario.robot.l2
    error = trace.local_error
    dq = np.max(error[:, 0:2], axis=1)
    dqdot = np.max(error[:, 2:4], axis=1)
    speed = np.max(np.abs(trace.qdot), axis=1)
    dtheta = np.max(error[:, 4:6], axis=1)
    per_step = (
        gains["x"] * reach * dq + gains["v"] * reach * (dqdot + speed * dq) + gains["m"] * dtheta
    )
    return float(np.sum(per_step))


@pytest.mark.slow
@pytest.mark.parametrize(("name", "law"), WELL_CONDITIONED)
def test_fast_path_default_tolerance_within_its_derived_global_error_bound(
    name: str, law: str
) -> None:
    """At rtol = 1e-8 the fast path stays within what its own local errors can add up to.

    The bound is derived (:func:`global_error_bound`), not a measured value plus a margin, so
    neither rounding nor an algebraically equal rewrite of the kernel decides the test; it is
    loose (it adds worst cases), and ``nox -s accuracy`` prints the deviation itself.
    """
    scenario = PAPER[name](law=law)
    trace = simulate(scenario)
    deviation = position_deviation(trace, tight_radau(scenario))
    assert deviation <= global_error_bound(trace)


@pytest.mark.slow
@pytest.mark.parametrize("name", PAPER)
def test_the_constant_barrier_within_its_derived_global_error_bound(name: str) -> None:
    """The constant barrier's runs (no cuts at ``z_i = 0``, a 100 rad/s mode) stay within what
    their own local errors can add up to, as the paper's design's do."""
    scenario = at_constant_limits(
        PAPER[name](law="sign-corrected"), "constant-barrier", (5e-3, -4e-3)
    )
    trace = simulate(scenario)
    deviation = position_deviation(trace, tight_radau(scenario))
    assert deviation <= global_error_bound(trace)


@pytest.mark.slow
def test_paper_static_under_the_printed_law_is_ill_conditioned() -> None:
    """Under (28) as printed, a 1e-9 m change of x(0) grows more than 1000-fold by t = 30 s
    (``nox -s accuracy`` prints the factor), so no integrator at rtol = 1e-8 follows that run
    to the micrometre; at rtol = 1e-10 the fast path stays within 2e-5 m of tight Radau."""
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


SMALL_KV = paper_static(gains=Gains(Kv=(1e-3, 1e-3)), horizon=4.0)


def test_the_joint_angles_stop_at_a_bounce_the_gap_coordinates_follow() -> None:
    """Under (28) as printed with Kv = 1e-3 I the end-effector comes within 1e-19 of the barrier
    at t = 2.6172 s and bounces. In the joint angles (the reference path on controller/) the
    integrator cannot follow it there and stops; the fast path goes on in the gap coordinates,
    through the bounce and more, to the blow-up of the energy at 2.6285 s."""
    joint = simulate(SMALL_KV, method="DOP853")
    assert joint.status.outcome is Outcome.BARRIER_REACHED
    assert joint.status.time == pytest.approx(2.6172, abs=1e-3)
    assert "max |xi|" in joint.status.reason and np.all(np.isfinite(joint.x))
    fast = simulate(SMALL_KV)
    in_gap = np.isfinite(fast.u[:, 0])
    assert fast.t[in_gap][0] == pytest.approx(2.6172, abs=1e-3)
    after = fast.t > joint.status.time + 1e-4
    # Inside the barrier past the stop: every u finite (1 - |xi| underflows to 0 as a double
    # where the approach is deeper than e^-745; u carries it).
    assert after.any() and np.all(np.isfinite(fast.u[after])) and np.min(fast.gap[after]) >= 0
    assert fast.status.outcome is Outcome.BARRIER_REACHED
    assert fast.status.time == pytest.approx(2.6285, abs=1e-3)
    assert fast.V2[-1] > 1e4 * fast.V2[0] and "1 - |xi|" in fast.status.reason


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


def test_a_prefix_is_the_first_steps_of_the_whole_run() -> None:
    """A run stopped early takes the whole run's steps (not those of a shorter horizon), so
    what a prefix shows the whole run shows at the same step."""
    scenario = paper_dynamic(law="sign-corrected", horizon=6.0)
    whole = simulate(scenario)
    prefix = simulate(scenario, until=1.234)
    assert prefix.status.completed and "prefix" in prefix.status.reason
    count = len(prefix.t)
    assert prefix.t[-2] < 1.234 <= prefix.t[-1] < whole.t[-1]
    np.testing.assert_array_equal(prefix.t, whole.t[:count])
    np.testing.assert_array_equal(prefix.x, whole.x[:count])
    with pytest.raises(ValueError, match="until"):
        simulate(scenario, until=1.0, method="DOP853")
