"""The two-link planar arm of Section IV, eq. (39), in joint and task space (eqs. 3-5).

Every function accepts stacked inputs: a joint vector has shape ``(..., 2)`` and a matrix shape
``(..., 2, 2)``, so the same code evaluates one state or a whole trajectory.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]


def solve2(matrix: Array, vector: Array) -> Array:
    """Solve the stacked 2x2 systems ``matrix @ out = vector`` by Cramer's rule."""
    a, b = matrix[..., 0, 0], matrix[..., 0, 1]
    c, d = matrix[..., 1, 0], matrix[..., 1, 1]
    det = a * d - b * c
    u, w = vector[..., 0], vector[..., 1]
    return np.stack(((d * u - b * w) / det, (a * w - c * u) / det), axis=-1)


def inverse2(matrix: Array) -> Array:
    """Inverse of stacked 2x2 matrices."""
    a, b = matrix[..., 0, 0], matrix[..., 0, 1]
    c, d = matrix[..., 1, 0], matrix[..., 1, 1]
    det = a * d - b * c
    return (
        np.stack((np.stack((d, -b), -1), np.stack((-c, a), -1)), -2)
        / np.asarray(det)[..., None, None]
    )


def matvec(matrix: Array, vector: Array) -> Array:
    """Stacked matrix-vector product."""
    out: Array = np.einsum("...ij,...j->...i", matrix, vector)
    return out


def _matrix(m11: Array, m12: Array, m21: Array, m22: Array) -> Array:
    return np.stack((np.stack((m11, m12), -1), np.stack((m21, m22), -1)), -2)


@dataclass(frozen=True)
class Robot:
    """Rigid two-link planar arm moving in a horizontal plane, eq. (39).

    The dynamics of (39) are those of point masses ``m1`` and ``m2`` at the distal ends of
    links of length ``l1`` and ``l2``; gravity and friction vanish (``G = F = 0``).

    Parameters
    ----------
    m1, m2
        Link masses in kg: the unknown parameters ``theta = [m1, m2]``.
    l1, l2
        Link lengths in m.
    base
        Position of the shoulder joint in the task frame, in m. The paper does not state it.
    """

    m1: float = 1.5
    m2: float = 1.0
    l1: float = 0.3
    l2: float = 0.3
    base: tuple[float, float] = (0.0, -0.35)

    @property
    def theta(self) -> Array:
        """The true parameter vector ``theta = [m1, m2]`` of eq. (5)."""
        return np.array([self.m1, self.m2])

    # -- joint space, eq. (39) -------------------------------------------------------------

    def inertia_basis(self, q: Array) -> tuple[Array, Array]:
        """Matrices ``A, B`` with ``M(q) = m1 A + m2 B``: the linear parameterisation of (39)."""
        c2 = np.cos(q[..., 1])
        l1, l2 = self.l1, self.l2
        zero = np.zeros_like(c2)
        a = _matrix(zero + l1**2, zero, zero, zero)
        b12 = l2**2 + l1 * l2 * c2
        b = _matrix(l1**2 + l2**2 + 2 * l1 * l2 * c2, b12, b12, zero + l2**2)
        return a, b

    def coriolis_basis(self, q: Array, qdot: Array) -> Array:
        """``B_C`` with ``C(q, qdot) = m2 B_C``, in the form that makes ``Mdot - 2C`` skew."""
        h = self.l1 * self.l2 * np.sin(q[..., 1])
        qd1, qd2 = qdot[..., 0], qdot[..., 1]
        return _matrix(-h * qd2, -h * (qd1 + qd2), h * qd1, np.zeros_like(h))

    def mass_matrix(self, q: Array, theta: Array | None = None) -> Array:
        """Joint-space inertia ``M(q)`` of eq. (39), for the true or a given ``theta``."""
        m1, m2 = (self.m1, self.m2) if theta is None else (theta[..., 0], theta[..., 1])
        a, b = self.inertia_basis(q)
        out: Array = np.asarray(m1)[..., None, None] * a + np.asarray(m2)[..., None, None] * b
        return out

    def coriolis(self, q: Array, qdot: Array, theta: Array | None = None) -> Array:
        """Coriolis and centrifugal matrix ``C(q, qdot)`` of eq. (39)."""
        m2 = self.m2 if theta is None else theta[..., 1]
        out: Array = np.asarray(m2)[..., None, None] * self.coriolis_basis(q, qdot)
        return out

    def joint_acceleration(self, q: Array, qdot: Array, tau: Array) -> Array:
        """``qddot`` solving eq. (1) with ``G = F = 0``: ``M qddot + C qdot = tau``."""
        rhs = tau - matvec(self.coriolis(q, qdot), qdot)
        return solve2(self.mass_matrix(q), rhs)

    # -- kinematics, eq. (3) ---------------------------------------------------------------

    def forward_kinematics(self, q: Array) -> Array:
        """End-effector position ``x = Omega(q)`` in the task frame, base included."""
        q1, q12 = q[..., 0], q[..., 0] + q[..., 1]
        x1 = self.base[0] + self.l1 * np.cos(q1) + self.l2 * np.cos(q12)
        x2 = self.base[1] + self.l1 * np.sin(q1) + self.l2 * np.sin(q12)
        return np.stack((x1, x2), axis=-1)

    def jacobian(self, q: Array) -> Array:
        """``J(q) = dOmega/dq``."""
        q1, q12 = q[..., 0], q[..., 0] + q[..., 1]
        s1, c1 = np.sin(q1), np.cos(q1)
        s12, c12 = np.sin(q12), np.cos(q12)
        l1, l2 = self.l1, self.l2
        return _matrix(-l1 * s1 - l2 * s12, -l2 * s12, l1 * c1 + l2 * c12, l2 * c12)

    def jacobian_dot(self, q: Array, qdot: Array) -> Array:
        """Time derivative ``Jdot(q, qdot)`` of the Jacobian."""
        q1, q12 = q[..., 0], q[..., 0] + q[..., 1]
        w1, w12 = qdot[..., 0], qdot[..., 0] + qdot[..., 1]
        s1, c1 = np.sin(q1), np.cos(q1)
        s12, c12 = np.sin(q12), np.cos(q12)
        l1, l2 = self.l1, self.l2
        return _matrix(
            -l1 * c1 * w1 - l2 * c12 * w12,
            -l2 * c12 * w12,
            -l1 * s1 * w1 - l2 * s12 * w12,
            -l2 * s12 * w12,
        )

    def elbow_cosine(self, x: Array) -> Array:
        """``cos q2`` of the configurations that place the end-effector at ``x``.

        Values outside ``[-1, 1]`` mean ``x`` is out of reach; ``|cos q2| = 1`` is a singularity.
        """
        r = x - np.asarray(self.base)
        out: Array = (np.sum(r * r, axis=-1) - self.l1**2 - self.l2**2) / (2 * self.l1 * self.l2)
        return out

    def inverse_kinematics(self, x: Array, elbow: int) -> Array:
        """Joint angles with ``Omega(q) = x`` on the branch ``sign(q2) = elbow`` (+1 or -1).

        Raises
        ------
        ValueError
            If ``x`` is out of reach of the arm.
        """
        c2 = self.elbow_cosine(x)
        if np.any(np.abs(c2) > 1):
            raise ValueError(f"point {x} is out of reach (cos q2 = {c2})")
        q2 = elbow * np.arccos(c2)
        r = x - np.asarray(self.base)
        q1 = np.arctan2(r[..., 1], r[..., 0]) - np.arctan2(
            self.l2 * np.sin(q2), self.l1 + self.l2 * np.cos(q2)
        )
        return np.stack((q1, q2), axis=-1)

    # -- task space, eqs. (4)-(5) ----------------------------------------------------------

    def task_inertia(self, q: Array, theta: Array | None = None) -> Array:
        """``Mx = J^-T M J^-1``, eq. (4)."""
        j_inv = inverse2(self.jacobian(q))
        return np.swapaxes(j_inv, -1, -2) @ self.mass_matrix(q, theta) @ j_inv

    def task_coriolis(self, q: Array, qdot: Array, theta: Array | None = None) -> Array:
        """``Cx = J^-T (C - M J^-1 Jdot) J^-1``, eq. (4)."""
        j_inv = inverse2(self.jacobian(q))
        inner = self.coriolis(q, qdot, theta) - self.mass_matrix(q, theta) @ j_inv @ (
            self.jacobian_dot(q, qdot)
        )
        return np.swapaxes(j_inv, -1, -2) @ inner @ j_inv

    def regressor(self, phi1: Array, phi2: Array, q: Array, qdot: Array) -> Array:
        """Regressor ``psi(phi1, phi2, x, xdot)`` of eq. (5): ``Mx phi1 + Cx phi2 = psi theta``.

        The task-space state is given through the joint state on the scenario's elbow branch,
        ``x = Omega(q)`` and ``xdot = J qdot``. Column ``k`` of the result multiplies ``theta[k]``.

        Notes
        -----
        With ``u = J^-1 (phi1 - Jdot J^-1 phi2)`` and ``w = J^-1 phi2``,
        ``Mx phi1 + Cx phi2 = J^-T (M u + C w)``; since ``M = m1 A + m2 B`` and ``C = m2 B_C``,
        ``psi = J^-T [A u, B u + B_C w]``.
        """
        jac = self.jacobian(q)
        w = solve2(jac, phi2)
        u = solve2(jac, phi1 - matvec(self.jacobian_dot(q, qdot), w))
        a, b = self.inertia_basis(q)
        jac_t = np.swapaxes(jac, -1, -2)
        col1 = solve2(jac_t, matvec(a, u))
        col2 = solve2(jac_t, matvec(b, u) + matvec(self.coriolis_basis(q, qdot), w))
        return np.stack((col1, col2), axis=-1)
