"""The arm of eq. (39) against an independent Euler-Lagrange derivation and finite differences."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp
from numpy.testing import assert_allclose

from controller import Robot
from controller.robot import matvec, solve2

ROBOT = Robot(m1=1.5, m2=1.0, l1=0.3, l2=0.25, base=(0.05, -0.35))


def random_states(rng: np.random.Generator, count: int = 50) -> tuple[np.ndarray, np.ndarray]:
    """Joint states away from the singularities ``q2 = 0, pi``."""
    q = np.column_stack(
        (
            rng.uniform(-np.pi, np.pi, count),
            rng.choice([-1, 1], count) * rng.uniform(0.3, 2.8, count),
        )
    )
    return q, rng.normal(size=(count, 2))


def lagrangian_dynamics() -> sp.Lambda:
    """``tau(q, qdot, qddot, m1, m2, l1, l2)`` of point masses at the link ends, by Lagrange."""
    t = sp.symbols("t")
    m1, m2, l1, l2 = sp.symbols("m1 m2 l1 l2", positive=True)
    q1, q2 = sp.Function("q1")(t), sp.Function("q2")(t)
    p1 = sp.Matrix([l1 * sp.cos(q1), l1 * sp.sin(q1)])
    p2 = p1 + sp.Matrix([l2 * sp.cos(q1 + q2), l2 * sp.sin(q1 + q2)])
    kinetic = (m1 * p1.diff(t).dot(p1.diff(t)) + m2 * p2.diff(t).dot(p2.diff(t))) / 2
    tau = [sp.diff(kinetic.diff(qi.diff(t)), t) - kinetic.diff(qi) for qi in (q1, q2)]
    a, b, va, vb, aa, ab = sp.symbols("a b va vb aa ab")
    subs = {
        q1.diff(t, 2): aa,
        q2.diff(t, 2): ab,
        q1.diff(t): va,
        q2.diff(t): vb,
        q1: a,
        q2: b,
    }
    tau = [sp.simplify(ti.subs(subs)) for ti in tau]
    return sp.lambdify((a, b, va, vb, aa, ab, m1, m2, l1, l2), tau, "numpy")


def test_joint_dynamics_match_euler_lagrange(rng: np.random.Generator) -> None:
    tau_of = lagrangian_dynamics()
    q, qdot = random_states(rng)
    qddot = rng.normal(size=q.shape)
    r = ROBOT
    ours = matvec(r.mass_matrix(q), qddot) + matvec(r.coriolis(q, qdot), qdot)
    theirs = np.column_stack(
        tau_of(
            q[:, 0],
            q[:, 1],
            qdot[:, 0],
            qdot[:, 1],
            qddot[:, 0],
            qddot[:, 1],
            r.m1,
            r.m2,
            r.l1,
            r.l2,
        )
    )
    assert_allclose(ours, theirs, rtol=1e-12, atol=1e-12)


def test_joint_dynamics_match_eq_39_as_printed(rng: np.random.Generator) -> None:
    q, qdot = random_states(rng)
    qdd = rng.normal(size=q.shape)
    m1, m2, l1, l2 = ROBOT.m1, ROBOT.m2, ROBOT.l1, ROBOT.l2
    c2, s2 = np.cos(q[:, 1]), np.sin(q[:, 1])
    tau1 = (
        m2 * l2**2 * (qdd[:, 0] + qdd[:, 1])
        + m2 * l1 * l2 * c2 * (2 * qdd[:, 0] + qdd[:, 1])
        + (m1 + m2) * l1**2 * qdd[:, 0]
        - m2 * l1 * l2 * s2 * qdot[:, 1] ** 2
        - 2 * m2 * l1 * l2 * s2 * qdot[:, 0] * qdot[:, 1]
    )
    tau2 = (
        m2 * l2**2 * (qdd[:, 0] + qdd[:, 1])
        + m2 * l1 * l2 * c2 * qdd[:, 0]
        + m2 * l1 * l2 * s2 * qdot[:, 0] ** 2
    )
    ours = matvec(ROBOT.mass_matrix(q), qdd) + matvec(ROBOT.coriolis(q, qdot), qdot)
    assert_allclose(ours, np.column_stack((tau1, tau2)), rtol=1e-12, atol=1e-12)


def test_mass_matrix_symmetric_positive_definite(rng: np.random.Generator) -> None:
    q, _ = random_states(rng)
    for m in (ROBOT.mass_matrix(q), ROBOT.task_inertia(q)):
        assert_allclose(m, np.swapaxes(m, -1, -2), rtol=1e-12)
        assert np.all(np.linalg.eigvalsh(m) > 0)


def directional_derivative(fun, q: np.ndarray, qdot: np.ndarray, h: float = 1e-6) -> np.ndarray:
    """``d/dt fun(q(t))`` along ``qdot``, by central differences."""
    return (fun(q + h * qdot) - fun(q - h * qdot)) / (2 * h)


def test_property_2_joint_space(rng: np.random.Generator) -> None:
    q, qdot = random_states(rng)
    n = directional_derivative(ROBOT.mass_matrix, q, qdot) - 2 * ROBOT.coriolis(q, qdot)
    assert_allclose(n, -np.swapaxes(n, -1, -2), atol=1e-8)


def test_property_2_task_space(rng: np.random.Generator) -> None:
    q, qdot = random_states(rng)
    mx_dot = directional_derivative(ROBOT.task_inertia, q, qdot)
    n = mx_dot - 2 * ROBOT.task_coriolis(q, qdot)
    scale = np.abs(mx_dot).max()
    assert_allclose(n, -np.swapaxes(n, -1, -2), atol=1e-7 * scale)


def test_property_3_regressor(rng: np.random.Generator) -> None:
    q, qdot = random_states(rng)
    phi1, phi2 = rng.normal(size=q.shape), rng.normal(size=q.shape)
    theta = rng.uniform(0.1, 5.0, size=q.shape)
    lhs = matvec(ROBOT.task_inertia(q, theta), phi1) + matvec(
        ROBOT.task_coriolis(q, qdot, theta), phi2
    )
    rhs = matvec(ROBOT.regressor(phi1, phi2, q, qdot), theta)
    assert_allclose(lhs, rhs, rtol=1e-9, atol=1e-9)


def test_task_space_dynamics_equal_joint_space(rng: np.random.Generator) -> None:
    """Eq. (2) with (4) holds along the joint motion: ``Mx xddot + Cx xdot = J^-T tau``."""
    q, qdot = random_states(rng)
    tau = rng.normal(size=q.shape)
    qddot = ROBOT.joint_acceleration(q, qdot, tau)
    jac = ROBOT.jacobian(q)
    xdot = matvec(jac, qdot)
    xddot = matvec(jac, qddot) + matvec(ROBOT.jacobian_dot(q, qdot), qdot)
    lhs = matvec(ROBOT.task_inertia(q), xddot) + matvec(ROBOT.task_coriolis(q, qdot), xdot)
    assert_allclose(lhs, solve2(np.swapaxes(jac, -1, -2), tau), rtol=1e-9, atol=1e-9)


def test_jacobian_by_finite_differences(rng: np.random.Generator) -> None:
    q, _ = random_states(rng)
    h = 1e-6
    for k in range(2):
        e = np.zeros(2)
        e[k] = h
        fd = (ROBOT.forward_kinematics(q + e) - ROBOT.forward_kinematics(q - e)) / (2 * h)
        assert_allclose(ROBOT.jacobian(q)[:, :, k], fd, atol=1e-9)


def test_jacobian_dot_by_finite_differences(rng: np.random.Generator) -> None:
    q, qdot = random_states(rng)
    assert_allclose(
        ROBOT.jacobian_dot(q, qdot), directional_derivative(ROBOT.jacobian, q, qdot), atol=1e-8
    )


@pytest.mark.parametrize("elbow", [1, -1])
def test_inverse_kinematics_inverts_forward(rng: np.random.Generator, elbow: int) -> None:
    q, _ = random_states(rng)
    q = q[np.sign(q[:, 1]) == elbow]
    back = ROBOT.inverse_kinematics(ROBOT.forward_kinematics(q), elbow)
    assert_allclose(np.angle(np.exp(1j * (back - q))), 0.0, atol=1e-9)


def test_inverse_kinematics_refuses_unreachable_point() -> None:
    with pytest.raises(ValueError, match="out of reach"):
        ROBOT.inverse_kinematics(np.array([2.0, 0.0]), 1)
