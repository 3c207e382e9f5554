"""The compiled kernel against the controller/ implementation, state by state."""

from __future__ import annotations

import numpy as np
import pytest
from helpers import assert_kernel_signals_are_controllers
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
    StaticBox,
    initial_state,
    paper_dynamic,
    paper_static,
    vector_field,
)
from controller.designs import DESIGNS
from verification import simulate
from verification.fastpath import _kernel
from verification.rechecks import field_mismatch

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
        assert _kernel.rhs(t, state, params, reference, kind, constraint, dy) == _kernel.OK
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
        y0, 1.0, params, reference, kind, constraint, 1e-8, 1e-10, 1000, 1e6, 1.0, False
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
    assert_kernel_signals_are_controllers(simulate(scenario.replace(horizon=3.0)))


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
    joint = np.zeros(2, bool)
    results = [
        _kernel.v2_step_tolerance(
            np.array([0.0, 1.0]), np.array([first, outside]), *packed, errors, joint
        )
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


def test_the_continuous_extension_is_scipys_rk45_dense_output() -> None:
    """The quartic extension that locates a crossing: scipy's ``RK45.P``, ending at the step's
    fifth-order end (``sum_r P[j, r] = b_j``), and ``_dense`` equal to scipy's own dense output
    of an ``RK45`` step on the kernel's field, to the rounding of the sums both form."""
    from scipy.integrate import RK45

    assert np.array_equal(_kernel._P, RK45.P)
    eps = np.finfo(float).eps
    weights = np.append(_kernel._A[6], 0.0)
    sums = _kernel._P.sum(axis=1)
    assert np.all(np.abs(sums - weights) <= 3 * eps * np.abs(_kernel._P).sum(axis=1))

    scenario = paper_static(law="sign-corrected")
    packed = _kernel.pack(scenario)

    def field(t: float, state: np.ndarray) -> np.ndarray:
        dy = np.empty(6)
        _kernel.rhs(t, np.ascontiguousarray(state), *packed, dy)
        return dy

    solver = RK45(field, 0.0, initial_state(scenario), 1.0, rtol=1e-8, atol=1e-10)
    for _ in range(5):
        solver.step()
    dense, h = solver.dense_output(), solver.t - solver.t_old
    k = np.ascontiguousarray(solver.K)
    for theta in (0.0, 0.125, 0.5, 0.9, 1.0):
        ours = [_kernel._dense(solver.y_old, k, h, theta, i) for i in range(6)]
        size = np.abs(solver.y_old) + h * np.abs(k).T @ np.abs(_kernel._P).sum(axis=1)
        assert np.all(np.abs(ours - dense(solver.t_old + theta * h)) <= 16 * eps * size), theta


@pytest.mark.parametrize(
    "scenario",
    [paper_static(law="sign-corrected", horizon=6.0), paper_dynamic(horizon=6.0)],
    ids=["static-corrected", "dynamic-printed"],
)
def test_a_step_across_z_equal_zero_ends_within_a_sliver_past_the_crossing(
    scenario: Scenario,
) -> None:
    """Where ``z_i`` changes sign over an accepted step, the step ends at most a sliver past
    the crossing: ``|z_i|`` at its end is at most what ``z_i`` moves in a sliver.

    The sliver is ``max(KINK_SLIVER h, KINK_STEP max(1, t))``. Over it ``z_i`` moves by at most
    ``sliver max|z_dot_i|``; the step resolves ``z_dot`` (its error control holds ``qdot`` to
    rtol), so over the step ``|z_dot_i|`` exceeds its value at the end by at most its change
    across the step, ``|z_dot_i(t_k+1) - z_dot_i(t_k)|``, to first order in ``h``. The trace's
    ``z`` and the kernel's crossing search evaluate the same forward kinematics, which round
    by a few ``eps`` of the arm's reach.
    """
    trace = simulate(scenario)
    z, z_dot = trace.z, trace.xdot - scenario.reference.sample(trace.t).xd_dot
    steps, axes = np.nonzero(np.sign(z[1:]) != np.sign(z[:-1]))
    assert steps.size >= 10, "too few crossings of z = 0 in the run: the test proves little"
    h = np.diff(trace.t)[steps]
    later = np.maximum(1.0, trace.t[steps])
    sliver = np.maximum(_kernel.KINK_SLIVER * h, _kernel.KINK_STEP * later)
    speed = np.abs(z_dot[steps + 1, axes]) + np.abs(z_dot[steps + 1, axes] - z_dot[steps, axes])
    reach = scenario.robot.l1 + scenario.robot.l2 + np.max(np.abs(trace.xd))
    rounding = 8 * np.finfo(float).eps * reach
    past = np.abs(z[steps + 1, axes])
    assert np.all(past <= sliver * speed + rounding), np.max(past / (sliver * speed + rounding))


def _slope_jump(scenario: Scenario, delta: float) -> tuple[float, float]:
    """How much the one-sided slopes of ``qddot`` differ where ``z_1`` crosses zero, along
    ``q_1`` from the state of the scenario's run where ``|z_1|`` is least, from differences of
    ``delta`` rad; and the size of ``qddot`` there."""
    packed = _kernel.pack(scenario)
    trace = simulate(scenario.replace(horizon=5.0))
    row = int(np.argmin(np.abs(trace.z[1:, 0]))) + 1
    t = float(trace.t[row])
    state = np.concatenate((trace.q[row], trace.qdot[row], trace.theta_hat[row]))
    xd1 = float(scenario.reference.sample(np.array(t)).xd[0])

    def at(q1: float) -> np.ndarray:
        y = state.copy()
        y[0] = q1
        return y

    def z1(q1: float) -> float:
        return float(scenario.robot.forward_kinematics(at(q1)[:2])[0] - xd1)

    low, high = state[0] - 0.01, state[0] + 0.01
    assert np.sign(z1(low)) != np.sign(z1(high)), "no crossing of z_1 = 0 on the path"
    for _ in range(200):
        middle = 0.5 * (low + high)
        low, high = (middle, high) if np.sign(z1(middle)) == np.sign(z1(low)) else (low, middle)
    root = 0.5 * (low + high)

    def qddot(q1: float) -> np.ndarray:
        dy = np.empty(6)
        assert _kernel.rhs(t, at(q1), *packed, dy) == 0
        return dy[2:4]

    right = (qddot(root + delta) - qddot(root)) / delta
    left = (qddot(root) - qddot(root - delta)) / delta
    return float(np.max(np.abs(right - left))), float(np.max(np.abs(qddot(root))))


@pytest.mark.parametrize(
    ("design", "kinked"),
    [("tv-asymmetric-blf", True), ("constant-barrier", False), ("quadratic", False)],
)
def test_only_limits_that_differ_across_z_equal_zero_kink_the_field(
    design: str, kinked: bool
) -> None:
    """The kernel cuts no step at a crossing for constant limits ``k_a = k_b``: there the two
    sides of ``z_i = 0`` are one analytic field, while the paper's ``k_a != k_b`` kinks it.

    At a kink the one-sided slopes differ by a jump that stays as the difference ``delta``
    shrinks; for a C2 field they differ by ``delta (f''(a) + f''(b)) / 2``, which shrinks with
    it. From ``delta = 1e-4`` to ``1e-5`` rad the jump keeps at least 0.8 of itself at a kink
    and at most 0.2 of itself (0.1, plus curvature's change over the interval) where the field
    is smooth, above the rounding of the differences, ``4 eps |qddot| / delta``.
    """
    scenario = paper_static(law="sign-corrected")
    centre, _ = DESIGNS[design].start_box(scenario)
    if design != "tv-asymmetric-blf":  # at xd(0): inside the constant limits too
        start = (float(centre[0]), float(centre[1]))
        scenario = scenario.replace(design=design, initial_position=start)
    (coarse, _), (fine, size) = _slope_jump(scenario, 1e-4), _slope_jump(scenario, 1e-5)
    if kinked:
        assert fine >= 0.8 * coarse > 0.0, (coarse, fine)
    else:
        assert fine <= 0.2 * coarse + 4 * np.finfo(float).eps * size / 1e-5, (coarse, fine)


@pytest.mark.parametrize("design", ["tv-asymmetric-blf", "constant-barrier", "quadratic"])
def test_a_step_of_the_fast_path_is_scipys_rk45_step(design: str) -> None:
    """A step of the fast path, from its start, is one step of scipy's ``rk_step`` with
    ``RK45``'s tableau over the same time, and its error estimate has the norm of scipy's
    estimate for that step, for each design (with and without cuts at ``z_i = 0``).

    Both evaluate the same sums in different orders, whose rounding the field then amplifies
    from stage to stage (by ``h |df/dy|``, 1e4 per kg along ``q`` for the constant barrier).
    A step of another pair, or of a tableau with a wrong entry, differs from this one by about
    its local error, which the error control holds near ``scale = atol + rtol |y|``, and its
    error estimate by a share of itself of order one: the state must agree to 1e-3 of
    ``scale`` and the norm to 1e-3 of itself, three orders above rounding (1e-15, against
    ``1e-3 scale >= 1e-13``) and three below a wrong step.
    """
    from scipy.integrate import RK45
    from scipy.integrate._ivp.rk import rk_step

    scenario = paper_static(law="sign-corrected")
    centre, _ = DESIGNS[design].start_box(scenario)
    if design != "tv-asymmetric-blf":
        start = (float(centre[0] + 1e-3), float(centre[1]))
        scenario = scenario.replace(design=design, initial_position=start)
    packed = _kernel.pack(scenario)
    rtol, atol = 1e-8, 1e-10
    _, t, y, errors, _, _, _, _ = _kernel.integrate(
        initial_state(scenario), scenario.horizon, *packed, rtol, atol, 10**4, 1e6, 0.5, False
    )
    h = t[-1] - t[-2]
    assert h > 1e-4, "the step compared is not one of the run's usual steps"

    def field(time: float, state: np.ndarray) -> np.ndarray:
        dy = np.empty(6)
        _kernel.rhs(time, np.ascontiguousarray(state), *packed, dy)
        return dy

    start_t, start_y = float(t[-2]), y[-2]
    solver = RK45(field, 0.0, start_y, 1.0)
    stages = solver.n_stages
    k = np.zeros((stages + 1, 6))
    end, _ = rk_step(
        field, start_t, start_y, field(start_t, start_y), h, solver.A, solver.B, solver.C, k
    )
    scale = atol + rtol * np.maximum(np.abs(start_y), np.abs(end))
    assert np.all(np.abs(y[-1] - end) <= 1e-3 * scale), np.abs(y[-1] - end) / scale
    expected = solver._estimate_error_norm(k, h, scale)
    norm = np.sqrt(np.mean((errors[-1] / scale) ** 2))
    assert norm == pytest.approx(expected, rel=1e-3), (norm, expected)


#: A corrected-law run that comes within 1e-12 of the barrier: the fast path goes on in the
#: gap coordinates there (the start at 0.999 kc_2 moving along the edge, V2(0) = 204).
APPROACH = Scenario(
    theta_hat0=(1.5, -1.0),
    initial_position=(0.13270046775299787, 0.09307421581618258),
    initial_velocity=(-0.865697009638696, 1e-08),
    elbow=-1,
    constraint=StaticBox(half_width=(0.14744496416999764, 0.09316738319938196)),
    reference=Lissajous(
        amplitude=(0.0074276225612318015, 0.04295028394229375),
        rate=(0.3507579502162552, 0.3507579502162552),
        phase=(-0.2153447237179833, 0.0),
        center=(0.0, 0.0015703839848019388),
    ),
    gains=Gains(Gamma=(0.01, 0.01)),
    law="sign-corrected",
    horizon=3.0,
)


@pytest.mark.parametrize(
    "scenario",
    [
        paper_static(law="sign-corrected", horizon=6.0),
        paper_dynamic(law="paper", horizon=6.0),
        paper_static(theta_hat0=(3.0, -1.0), gains=Gains(Gamma=(0.01, 0.01)), horizon=6.0),
        APPROACH,
    ],
    ids=["static-corrected", "dynamic-printed", "far-estimate-slow-adaptation", "approach"],
)
def test_v2_step_tolerance_equals_finite_differences_along_every_component(
    scenario: Scenario,
) -> None:
    """The exact gradients along qdot and theta_hat (kinetic and adaptive parts of V2) give
    the tolerance that forward differences of V2 along all six components give, in the
    coordinates each row was integrated in (the gap coordinates after an approach)."""
    trace = simulate(scenario)
    t = np.ascontiguousarray(trace.t)
    in_gap = np.isfinite(trace.u[:, 0])
    assert in_gap.any() or scenario is not APPROACH
    y = np.column_stack((np.where(in_gap[:, None], trace.u, trace.q), trace.qdot, trace.theta_hat))
    packed = _kernel.pack(scenario)
    column = _kernel.SIGNALS.index("V2")

    def v2(states: np.ndarray) -> np.ndarray:
        out = _kernel.signals_along(t, states, *packed)[:, column]
        gap_rows = _kernel.signals_along(t, states, *packed, _kernel.GAP)[:, column]
        return np.where(in_gap, gap_rows, out)

    centre = v2(y)
    expected = np.zeros(len(t))
    for i in range(6):
        h = 1e-7 * np.maximum(1.0, np.abs(y[:, i]))
        moved = y.copy()
        moved[:, i] += h
        expected += np.abs((v2(moved) - centre) / h) * trace.local_error[:, i]
    found = _kernel.v2_step_tolerance(
        t, y, *packed, np.ascontiguousarray(trace.local_error), in_gap
    )
    judged = (expected > 0) & np.isfinite(expected)
    assert judged.sum() > 100 and judged[in_gap].sum() == in_gap.sum()
    # Forward differences err by h |V2''| / 2: 1e-7 relative steps, a few 1e-4 at most.
    assert_allclose(found[judged], expected[judged], rtol=1e-3)


def _gap_state(scenario: Scenario, t: float, state: np.ndarray) -> np.ndarray:
    out = np.empty(7)
    _kernel.to_gap(t, np.ascontiguousarray(state), *_kernel.pack(scenario), out)
    return out


@pytest.mark.parametrize("scenario", SCENARIOS[:4], ids=range(4))
def test_the_gap_field_is_the_joint_field_in_other_coordinates(
    scenario: Scenario, rng: np.random.Generator
) -> None:
    """Against the rescaled time, dt/ds = sech^2(u1) sech^2(u2), d(qdot, theta_hat)/ds =
    sigma times the joint field, and du/ds = sigma times the rate of u = atanh((z - c) / h)
    along the joint flow, taken here by central differences of u over the flow."""
    packed = _kernel.pack(scenario)
    joint, rescaled = np.empty(6), np.empty(7)
    for t, state in states_inside(scenario, rng, 30):
        gap = _gap_state(scenario, t, state)
        assert _kernel.rescaled(gap, *packed, rescaled) == _kernel.OK
        assert _kernel.rhs(t, state, *packed, joint) == _kernel.OK
        sigma = np.prod(1.0 / np.cosh(gap[1:3]) ** 2)
        assert rescaled[0] == pytest.approx(sigma, rel=1e-12)
        assert_allclose(rescaled[3:] / sigma, joint[2:], rtol=1e-9, atol=1e-12)
        h = 1e-6
        ahead = _gap_state(scenario, t + h, state + h * joint)
        behind = _gap_state(scenario, t - h, state - h * joint)
        rate = (ahead[1:3] - behind[1:3]) / (2 * h)
        assert_allclose(rescaled[1:3] / sigma, rate, rtol=1e-6, atol=1e-9)


def test_the_joint_angles_come_back_from_the_gap_coordinates(rng: np.random.Generator) -> None:
    scenario = SCENARIOS[3]  # elbow -1, a base off the axis
    packed = _kernel.pack(scenario)
    for t, state in states_inside(scenario, rng, 30):
        gap = _gap_state(scenario, t, state)
        back = _kernel.joint_states(np.array([t]), gap[None, 1:].copy(), *packed)[0]
        assert_allclose(back, state, atol=1e-13)


def test_the_gap_coordinates_keep_the_distance_where_the_joint_angles_round_it() -> None:
    """At |u| = 40 and 300 (1 - |xi| ~ 1e-35 and 1e-261, far below what x resolves) the gap, V1
    and sigma g, formed from logarithms, equal a 400-digit evaluation of their definitions from
    the same u. sigma g is read off the field itself: M J^-1 of the change of sigma qddot when
    the coupling is dropped."""
    import mpmath

    from verification.catalog import COUPLING_DROPPED

    mpmath.mp.dps = 400  # 1 - xi ~ 1e-261 at u = 300
    scenario = Scenario(law="sign-corrected")
    packed = _kernel.pack(scenario)
    dropped = (packed[0].copy(), *packed[1:])
    dropped[0][_kernel.MUTATION_SLOT] = COUPLING_DROPPED
    t = 0.7
    reference, limits = scenario.signals_at(np.array([t]))
    ka, kb = limits.kc[0] + reference.xd[0], limits.kc[0] - reference.xd[0]
    for u in ((40.0, 0.2), (-40.0, 0.3), (300.0, -0.1), (0.4, -300.0)):
        y = np.array([*u, 0.1, -0.2, 1.0, 0.5])
        row = _kernel.signals_along(np.array([t]), y[None, :], *packed, _kernel.GAP)[0]
        column = {name: row[i] for i, name in enumerate(_kernel.SIGNALS)}
        full, without = np.empty(7), np.empty(7)
        state = np.concatenate(([t], y))
        assert _kernel.rescaled(state, *packed, full) == _kernel.OK
        assert _kernel.rescaled(state, *dropped, without) == _kernel.OK
        q = _kernel.joint_states(np.array([t]), y[None, :], *packed)[0, :2]
        robot = scenario.robot
        change = robot.mass_matrix(q) @ (full - without)[3:5]
        scaled_g = np.linalg.solve(robot.jacobian(q).T, change)
        sigma = 1 / (mpmath.cosh(u[0]) ** 2 * mpmath.cosh(u[1]) ** 2)
        energy = mpmath.mpf(0)
        for axis in (0, 1):
            a, b = mpmath.mpf(ka[axis]), mpmath.mpf(kb[axis])
            z = (b - a) / 2 + (a + b) / 2 * mpmath.tanh(u[axis])
            k = b if z > 0 else a
            xi = z / k
            energy += -mpmath.log(1 - xi**2) / 2
            assert column[f"gap{axis + 1}"] == pytest.approx(float(1 - abs(xi)), rel=1e-12)
            expected = float(-xi / (k * (1 - xi**2)) * sigma)
            assert scaled_g[axis] == pytest.approx(expected, rel=1e-9, abs=1e-12), (u, axis)
        assert column["V1"] == pytest.approx(float(energy), rel=1e-12)


@pytest.mark.parametrize("make", [paper_static, paper_dynamic], ids=["static", "dynamic"])
def test_the_gap_and_the_joint_coordinates_give_one_run(make) -> None:
    """DOP853 on the same equations in both coordinate systems, against t and against the
    rescaled time, ends at the same state at the horizon: within what the two runs' local
    errors allow (each step's allowed error in q, kink bounds included, summed over the run and
    taken to x by |J| <= l1 + l2; the loop amplifies a change of state by ~1 over a second)."""
    scenario = make(law="sign-corrected", horizon=1.0)
    options = {"method": "DOP853", "rtol": 1e-10, "atol": 1e-12, "compiled_rhs": True}
    joint = simulate(scenario, **options)
    gap = simulate(scenario, coordinates="gap", **options)
    assert joint.status.completed and gap.status.completed
    assert gap.t[-1] == joint.t[-1] == scenario.horizon and np.isfinite(gap.u).all()
    reach = scenario.robot.l1 + scenario.robot.l2
    allowed = 2 * reach * float(np.sum(np.max(joint.local_error[:, 0:2], axis=1)))
    assert np.max(np.abs(gap.x[-1] - joint.x[-1])) < allowed, allowed


def test_a_flag_passed_at_run_time_compiles_one_callee_for_every_value() -> None:
    """``_kernel._at_run_time`` hands a constant on as a run-time value: a compiled callee of
    it gets one signature for ``True`` and ``False`` (with the constants themselves, numba
    compiles one per literal, as it does for ``evaluate``'s flags without it)."""
    import numba

    @numba.njit
    def callee(flag: bool, mode: int) -> int:
        return mode + 1 if flag else mode - 1

    @numba.njit
    def through_run_time() -> int:
        on, off = _kernel._at_run_time(True), _kernel._at_run_time(False)
        return callee(on, _kernel._at_run_time(_kernel.JOINT)) + callee(
            off, _kernel._at_run_time(1)
        )

    @numba.njit
    def as_literals() -> int:
        return callee(True, _kernel.JOINT) + callee(False, 1)

    assert through_run_time() == (_kernel.JOINT + 1) + 0
    assert len(callee.signatures) == 1
    assert as_literals() == through_run_time()
    assert len(callee.signatures) == 3  # the two literal combinations, compiled apart


def test_the_fields_agree_under_a_torque_limit_and_a_kernel_blind_to_it_is_caught(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """Along a run whose law asks for more than the limit, controller/'s field (which cuts the
    torque at the plant) and the kernel's agree within their rounding bounds; a kernel packed
    without the limit (planted in ``pack``) is a disagreement the audit measures."""
    limited = paper_static(law="sign-corrected", horizon=3.0, torque_limit=(5.0, 3.0))
    trace = simulate(limited)
    assert np.any(np.abs(trace.tau) > np.asarray(limited.torque_limit))
    assert np.all(np.abs(trace.tau_applied) <= np.asarray(limited.torque_limit))
    share, compared, _, _ = field_mismatch(trace)
    assert share <= 1.0 and compared >= 2 * len(trace.t) - 1 - 10
    packed = _kernel.pack
    monkeypatch.setattr(_kernel, "pack", lambda s: packed(s.replace(torque_limit=None)))
    blind, _, _, _ = field_mismatch(trace)
    assert blind > 1e6, blind
