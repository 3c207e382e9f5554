"""The baseline a user would write: the paper's closed loop in plain numpy, integrated by solve_ivp.

Self-contained on purpose (it imports nothing from the harness), one state at a time, with
``np.linalg`` for every inverse. ``bench.py`` times it against the harness's two paths, and
``tests/verification/test_baseline.py`` checks that it computes the same closed loop.
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp
from scipy.integrate._ivp.ivp import OdeResult

M1, M2, L1, L2 = 1.5, 1.0, 0.3, 0.3
BASE = np.array([0.0, -0.35])
LAM, GAMMA, KV, KZ = 1.0, np.eye(2), np.eye(2), np.array([4.0, 4.0])
KC = 0.15


def reference(t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    c, s = np.cos(0.5 * t), np.sin(0.5 * t)
    return 0.14 * np.array([c, s]), 0.07 * np.array([-s, c]), 0.035 * np.array([-c, -s])


def kinematics(q: np.ndarray, qdot: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    s1, c1, s12, c12 = np.sin(q[0]), np.cos(q[0]), np.sin(q[0] + q[1]), np.cos(q[0] + q[1])
    x = BASE + np.array([L1 * c1 + L2 * c12, L1 * s1 + L2 * s12])
    jac = np.array([[-L1 * s1 - L2 * s12, -L2 * s12], [L1 * c1 + L2 * c12, L2 * c12]])
    w1, w12 = qdot[0], qdot[0] + qdot[1]
    jac_dot = np.array(
        [
            [-L1 * c1 * w1 - L2 * c12 * w12, -L2 * c12 * w12],
            [-L1 * s1 * w1 - L2 * s12 * w12, -L2 * s12 * w12],
        ]
    )
    return x, jac, jac_dot


def dynamics(
    q: np.ndarray, qdot: np.ndarray, m1: float, m2: float
) -> tuple[np.ndarray, np.ndarray]:
    c2, s2 = np.cos(q[1]), np.sin(q[1])
    m = np.array(
        [
            [
                (m1 + m2) * L1**2 + m2 * L2**2 + 2 * m2 * L1 * L2 * c2,
                m2 * L2**2 + m2 * L1 * L2 * c2,
            ],
            [m2 * L2**2 + m2 * L1 * L2 * c2, m2 * L2**2],
        ]
    )
    h = m2 * L1 * L2 * s2
    c = np.array([[-h * qdot[1], -h * (qdot[0] + qdot[1])], [h * qdot[0], 0.0]])
    return m, c


def rhs(t: float, y: np.ndarray) -> np.ndarray:
    q, qdot, theta_hat = y[0:2], y[2:4], y[4:6]
    x, jac, jac_dot = kinematics(q, qdot)
    jinv = np.linalg.inv(jac)
    xdot = jac @ qdot
    xd, xd_dot, xd_ddot = reference(t)
    ka, kb = KC + xd, KC - xd
    ka_dot, kb_dot, ka_ddot, kb_ddot = xd_dot, -xd_dot, xd_ddot, -xd_ddot
    z, z_dot = x - xd, xdot - xd_dot
    k = np.where(z > 0, kb, ka)
    k_dot = np.where(z > 0, kb_dot, ka_dot)
    s = np.sqrt((ka_dot / ka) ** 2 + (kb_dot / kb) ** 2 + LAM)
    s_dot = (
        (ka_dot / ka) * (ka_ddot / ka - (ka_dot / ka) ** 2)
        + (kb_dot / kb) * (kb_ddot / kb - (kb_dot / kb) ** 2)
    ) / s
    alpha = -KZ * z**3 / k**2 + xd_dot - z * s
    alpha_dot = (
        -3 * KZ * z**2 * z_dot / k**2
        + 2 * KZ * z**3 * k_dot / k**3
        + xd_ddot
        - z_dot * s
        - z * s_dot
    )
    xi = z / k
    g = -xi / (k * (1 - xi**2))
    v = xdot - alpha
    psi = np.zeros((2, 2))
    for j, unit in enumerate(np.eye(2)):
        mj, cj = dynamics(q, qdot, *unit)
        mx = jinv.T @ mj @ jinv
        cx = jinv.T @ (cj - mj @ jinv @ jac_dot) @ jinv
        psi[:, j] = mx @ alpha_dot + cx @ alpha
    f = -KV @ v + psi @ theta_hat + g
    tau = jac.T @ f
    m, c = dynamics(q, qdot, M1, M2)
    qddot = np.linalg.solve(m, tau - c @ qdot)
    return np.concatenate((qdot, qddot, GAMMA @ psi.T @ v))


def initial_state() -> np.ndarray:
    r = -BASE
    q2 = np.arccos((r @ r - L1**2 - L2**2) / (2 * L1 * L2))
    q1 = np.arctan2(r[1], r[0]) - np.arctan2(L2 * np.sin(q2), L1 + L2 * np.cos(q2))
    return np.array([q1, q2, 0.0, 0.0, 0.0, 0.0])


def simulate(horizon: float = 30.0, rtol: float = 1e-8, atol: float = 1e-10) -> OdeResult:
    """The paper's static scenario, Section IV-A, with RK45 (``solve_ivp``'s default)."""
    return solve_ivp(rhs, (0.0, horizon), initial_state(), rtol=rtol, atol=atol)
