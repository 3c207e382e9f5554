"""The closed loop of Theorem 1: plant (39) under the controller (20), (28)-(30).

The state is ``[q1, q2, qdot1, qdot2, theta_hat1, theta_hat2]``: the arm is integrated in joint
space, eq. (1), and the controller sees only the measured task-space position and velocity.
The scenario's design (:mod:`controller.designs`) gives the limits, ``V1`` and the coupling ``g``;
the backstepping of Step 2 is shared.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from controller import blf
from controller.blf import BarrierLimits
from controller.designs import design_of
from controller.references import as_times
from controller.robot import matvec
from controller.scenarios import Scenario, saturated

Array = NDArray[np.float64]


@dataclass(frozen=True)
class ClosedLoopSignals:
    """Every signal of the closed loop and of its proof at one or many states.

    Arrays have shape ``(..., 2)`` (``psi``: ``(..., 2, 2)``; ``V1``, ``V2``: ``(...)``).
    ``V2`` uses the true parameters, which the controller never sees.
    """

    x: Array
    xdot: Array
    xd: Array
    xd_dot: Array
    kc: Array
    limits: BarrierLimits
    z: Array
    xi: Array
    alpha: Array
    alpha_dot: Array
    v: Array
    g: Array
    psi: Array
    f: Array
    tau: Array
    theta_hat_dot: Array
    V1: Array
    V2: Array


def initial_state(scenario: Scenario) -> Array:
    """Joint-space state at ``t = 0`` from the task-space initial conditions and the elbow."""
    robot = scenario.robot
    q0 = robot.inverse_kinematics(np.asarray(scenario.initial_position, float), scenario.elbow)
    qdot0 = np.linalg.solve(robot.jacobian(q0), np.asarray(scenario.initial_velocity, float))
    return np.concatenate((q0, qdot0, np.asarray(scenario.theta_hat0, float)))


def evaluate(
    scenario: Scenario, t: ArrayLike, q: Array, qdot: Array, theta_hat: Array
) -> ClosedLoopSignals:
    """Controller and proof signals at time(s) ``t`` and joint state(s) ``(q, qdot, theta_hat)``.

    Raises
    ------
    ValueError
        For a mutant law (``mutation != 0``), which exists only on the fast path.
    """
    law = blf.law_named(scenario.law)
    if law.mutation:
        raise ValueError(f"law {law.name!r} is a mutant of the harness; only the fast path runs it")
    robot, gains, design = scenario.robot, scenario.gains, design_of(scenario)
    reference, constraint = scenario.signals_at(as_times(t))
    limits = design.limits(scenario, constraint, reference)
    jac = robot.jacobian(q)
    x = robot.forward_kinematics(q)
    xdot = matvec(jac, qdot)
    z = x - reference.xd
    z_dot = xdot - reference.xd_dot
    alpha = blf.stabilising_function(z, limits, reference.xd_dot, gains)
    alpha_dot = blf.stabilising_function_rate(z, z_dot, limits, reference.xd_ddot, gains)
    v = xdot - alpha
    g = design.coupling(z, limits)
    psi = robot.regressor(alpha_dot, alpha, q, qdot)
    f = blf.task_force(v, psi, theta_hat, g, gains)
    tau = matvec(np.swapaxes(jac, -1, -2), f)
    theta_hat_dot = blf.adaptation_rate(law, gains, psi, v)
    xi = design.barrier_variable(z, limits)
    v1 = design.energy(z, limits)
    theta_tilde = theta_hat - robot.theta
    v2 = (
        v1
        + 0.5 * np.einsum("...i,...i->...", v, matvec(robot.task_inertia(q), v))
        + 0.5 * np.sum(theta_tilde**2 / np.asarray(gains.Gamma), axis=-1)
    )
    return ClosedLoopSignals(
        x=x,
        xdot=xdot,
        xd=reference.xd,
        xd_dot=reference.xd_dot,
        kc=constraint.kc,
        limits=limits,
        z=z,
        xi=xi,
        alpha=alpha,
        alpha_dot=alpha_dot,
        v=v,
        g=g,
        psi=psi,
        f=f,
        tau=tau,
        theta_hat_dot=theta_hat_dot,
        V1=v1,
        V2=v2,
    )


def vector_field(scenario: Scenario, t: ArrayLike, state: Array) -> Array:
    """Time derivative of the closed-loop state ``[q, qdot, theta_hat]``.

    The plant receives the law's ``tau`` cut to the scenario's torque limit, if it has one.

    Outside the barrier's domain (some ``|xi_i| >= 1``, for a design with a barrier) the
    controller is undefined and every component is ``nan``, so that an integrator rejects a trial
    step that leaves the domain.
    """
    q, qdot, theta_hat = state[..., 0:2], state[..., 2:4], state[..., 4:6]
    signals = evaluate(scenario, t, q, qdot, theta_hat)
    applied = saturated(signals.tau, scenario.torque_limit)
    qddot = scenario.robot.joint_acceleration(q, qdot, applied)
    out = np.concatenate((qdot, qddot, signals.theta_hat_dot), axis=-1)
    outside = ~design_of(scenario).inside(signals.xi)
    return np.where(outside[..., None], np.nan, out)
