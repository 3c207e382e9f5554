"""Properties 1-3 of the plant (Section II, eqs. (4)-(5)), checked numerically on a workspace.

Each check takes a :class:`Workspace` (joint states of a region) and returns a
:class:`NumericalResult` whose margin is in units of a derived rounding allowance: statements
about the robot model alone, so they need only ``controller/`` and numpy.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from controller import Robot, Scenario
from controller.robot import inverse2, matvec

Array = NDArray[np.float64]

#: Unit roundoff of double precision.
UNIT_ROUNDOFF = float(np.finfo(float).eps) / 2
#: Factor on the rounding bounds of the numerical checks: they are first-order estimates of the
#: error of a few 2x2 products and inversions, not rigorous bounds.
ROUNDING_SAFETY = 10.0
#: Positions per axis of the workspace grid, and end-effector speeds per axis (m/s).
WORKSPACE_GRID = 15
SPEEDS = (-0.5, -0.1, 0.0, 0.2, 1.0)
#: Time step of the central differences of Mx along the motion (Property 2), in s: the
#: truncation error ~ h^2 |Mx'''| / 6 and the rounding ~ u |Mx| / h are both below 1e-9 |Mx|.
MX_DOT_STEP = 1e-4


@dataclass(frozen=True)
class Workspace:
    """Joint states covering a region: each grid position at each end-effector velocity."""

    robot: Robot
    q: Array
    qdot: Array


def workspace(
    scenario: Scenario, grid: int = WORKSPACE_GRID, speeds: tuple[float, ...] = SPEEDS
) -> Workspace:
    """The states of the box ``|x_i| <= C_i`` on a ``grid`` x ``grid`` lattice.

    The box is the constraint's bound, which holds every position the limits admit. Each lattice
    point is taken at every velocity ``(s1, s2)`` of ``speeds`` x ``speeds``, on the scenario's
    elbow branch.
    """
    bound = scenario.constraint.bound()
    axes = [np.linspace(-c, c, grid) for c in bound]
    x = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, 2)
    xdot = np.stack(np.meshgrid(speeds, speeds, indexing="ij"), -1).reshape(-1, 2)
    x = np.repeat(x, len(xdot), axis=0)
    xdot = np.tile(xdot, (grid * grid, 1))
    robot = scenario.robot
    q = robot.inverse_kinematics(x, scenario.elbow)
    qdot = matvec(inverse2(robot.jacobian(q)), xdot)
    return Workspace(robot, q, qdot)


#: States the workspace checks draw i.i.d. besides the grid, and their speed range (m/s).
WORKSPACE_DRAWS = 10_000
WORKSPACE_SPEED = 1.0


def random_workspace(scenario: Scenario, n: int = WORKSPACE_DRAWS, seed: int = 0) -> Workspace:
    """``n`` states drawn independently, on the scenario's elbow branch.

    The end-effector is uniform on the box ``|x_i| <= C_i`` of :func:`workspace`, its velocity
    uniform on ``[-WORKSPACE_SPEED, WORKSPACE_SPEED]^2`` m/s: the distribution a workspace check's
    bound is about.
    """
    rng = np.random.default_rng(seed)
    bound = np.asarray(scenario.constraint.bound())
    x = rng.uniform(-bound, bound, (n, 2))
    xdot = rng.uniform(-WORKSPACE_SPEED, WORKSPACE_SPEED, (n, 2))
    robot = scenario.robot
    q = robot.inverse_kinematics(x, scenario.elbow)
    return Workspace(robot, q, matvec(inverse2(robot.jacobian(q)), xdot))


def _norm(matrix: Array) -> Array:
    """The spectral norm of stacked matrices."""
    out: Array = np.linalg.norm(matrix, ord=2, axis=(-2, -1))
    return out


def _cond(matrix: Array) -> Array:
    out: Array = np.linalg.cond(matrix)
    return out


def _inertia_rounding(space: Workspace) -> Array:
    """A first-order bound on the rounding of ``Mx`` in spectral norm, at each state.

    Each inverse of a 2x2 matrix by Cramer's rule has a relative error of about ``4 u kappa``;
    ``Mx = J^-T M J^-1`` carries that of ``J^-1`` twice plus ``4 u`` from two products, relative
    to ``|J^-1|^2 |M|``; its second derivation ``(J M^-1 J^T)^-1`` carries ``4 u kappa(M)``,
    ``4 u`` and ``4 u kappa(Mx)``. The sum of both, times :data:`ROUNDING_SAFETY`, bounds
    their difference.
    """
    robot, q = space.robot, space.q
    jac, mass = robot.jacobian(q), robot.mass_matrix(q)
    mx = robot.task_inertia(q)
    relative_error = 8 * _cond(jac) + 4 * _cond(mass) + 4 * _cond(mx) + 8
    scale = _norm(inverse2(jac)) ** 2 * _norm(mass)
    out: Array = ROUNDING_SAFETY * UNIT_ROUNDOFF * relative_error * scale
    return out


@dataclass(frozen=True)
class NumericalResult:
    """A numerical check's outcome: its ``status``, its worst ``margin`` and a sentence.

    ``status`` is ``holds`` or ``violated``; ``margin`` is in units of its tolerance (negative when
    violated).
    """

    status: str
    margin: float
    detail: str
    #: The margin at each state (workspace checks), to count violations among i.i.d. states.
    margins: Array | None = field(default=None, repr=False)
    #: ``{"n", "violations", "upper_95"}`` over i.i.d. states, when the check drew some.
    iid: dict[str, Any] | None = None


def _result(
    name: str, margin: Array, states: int, describe: Callable[[int], str]
) -> NumericalResult:
    k = int(np.argmin(margin))
    worst_margin = float(margin[k])
    status = "holds" if worst_margin >= 0 else "violated"
    detail = f"{name} at {states} states; worst: {describe(k)}"
    return NumericalResult(status, worst_margin, detail, margin)


def property_1(space: Workspace) -> NumericalResult:
    """Property 1: ``Mx`` symmetric positive definite at every state of ``space``.

    Three margins, each in units of the rounding bound ``e`` of :func:`_inertia_rounding`:
    ``|Mx - Mx^T| <= e``; ``|Mx - (J M^-1 J^T)^-1| <= e`` (a second derivation, symmetric by
    construction); and the least eigenvalue of the symmetric part ``> e`` (Weyl: a rounding of
    norm ``e`` moves an eigenvalue by at most ``e``).
    """
    robot, q = space.robot, space.q
    mx = robot.task_inertia(q)
    jac = robot.jacobian(q)
    second = inverse2(jac @ inverse2(robot.mass_matrix(q)) @ np.swapaxes(jac, -1, -2))
    bound = _inertia_rounding(space)
    asymmetry = _norm(mx - np.swapaxes(mx, -1, -2))
    gap = _norm(mx - second)
    least = np.linalg.eigvalsh((mx + np.swapaxes(mx, -1, -2)) / 2)[..., 0]
    margin = np.minimum.reduce(
        ((bound - asymmetry) / bound, (bound - gap) / bound, least / bound - 1)
    )

    def describe(k: int) -> str:
        return (
            f"|Mx - Mx^T| = {asymmetry[k]:.3g}, |Mx - (J M^-1 J^T)^-1| = {gap[k]:.3g}, "
            f"least eigenvalue {least[k]:.4g} kg, rounding bound {bound[k]:.3g}"
        )

    return _result("Property 1", margin, len(q), describe)


def property_2(space: Workspace, step: float = MX_DOT_STEP) -> NumericalResult:
    """Property 2: ``S = Mx_dot - 2 Cx`` skew-symmetric at every state of ``space``.

    ``Mx_dot`` is the central difference of ``Mx(q(t))`` along ``q(t) = q + t qdot`` with step
    ``h`` (``Mx`` depends on the position only). Allowed for ``|S + S^T|``: twice the
    difference's error, estimated as ``|D(h) - D(2h)|`` (three times its truncation error) plus
    the rounding of ``Mx`` over ``h``, plus twice the rounding of ``Cx`` (taken as that of
    ``Mx`` scaled by ``|Cx| / |Mx|``), times :data:`ROUNDING_SAFETY` for the estimate.
    """
    robot, q, qdot = space.robot, space.q, space.qdot

    def difference(h: float) -> Array:
        out: Array = (robot.task_inertia(q + h * qdot) - robot.task_inertia(q - h * qdot)) / (2 * h)
        return out

    mx_dot, coarse = difference(step), difference(2 * step)
    cx = robot.task_coriolis(q, qdot)
    s = mx_dot - 2 * cx
    excess = _norm(s + np.swapaxes(s, -1, -2))
    rounding = _inertia_rounding(space)
    mx_norm = _norm(robot.task_inertia(q))
    allowed = 2 * (_norm(mx_dot - coarse) + rounding / step) + 2 * rounding * _norm(cx) / mx_norm
    allowed = ROUNDING_SAFETY * allowed + 1e-300
    margin = (allowed - excess) / allowed

    def describe(k: int) -> str:
        return f"|S + S^T| = {excess[k]:.3g} against an allowance of {allowed[k]:.3g}"

    return _result("Property 2", margin, len(q), describe)


def property_3(space: Workspace, draws: int = 3, seed: int = 0) -> NumericalResult:
    """Property 3: ``Mx phi1 + Cx phi2 = psi(phi1, phi2, x, xdot) theta`` (5), ``Gx = Fx = 0``.

    At every state of ``space``, for ``draws`` random ``phi1, phi2`` (standard normal) and random
    ``theta`` (uniform in ``[0.1, 5]`` kg each: (5) holds for any parameters, not only the true
    ones), the left side from (4) against the regressor's. Allowed: :data:`ROUNDING_SAFETY` times
    ``(12 kappa(J)^2 + 8) u`` relative to ``|Mx| |phi1| + |Cx| |phi2|``: each side solves or
    inverts ``J`` three times (the regressor ``J^-1`` twice, nested, and ``J^-T`` once; (4)
    ``J^-1`` and ``J^-T``), each with a relative error of ``4 u kappa(J)``, which the nesting
    compounds to at most ``12 u kappa(J)^2``; the products add ``8 u``.
    """
    robot, q, qdot = space.robot, space.q, space.qdot
    rng = np.random.default_rng(seed)
    kappa = _cond(robot.jacobian(q))
    margins = []
    for _ in range(draws):
        phi1, phi2 = rng.standard_normal(q.shape), rng.standard_normal(q.shape)
        theta = rng.uniform(0.1, 5.0, q.shape)
        mx, cx = robot.task_inertia(q, theta), robot.task_coriolis(q, qdot, theta)
        left = matvec(mx, phi1) + matvec(cx, phi2)
        right = matvec(robot.regressor(phi1, phi2, q, qdot), theta)
        size = _norm(mx) * np.linalg.norm(phi1, axis=-1) + _norm(cx) * np.linalg.norm(phi2, axis=-1)
        allowed = ROUNDING_SAFETY * UNIT_ROUNDOFF * (12 * kappa**2 + 8) * size + 1e-300
        margins.append((allowed - np.linalg.norm(left - right, axis=-1)) / allowed)
    margin = np.min(margins, axis=0)

    def describe(k: int) -> str:
        return f"margin {margin[k]:.3g} of the rounding allowance at q = {q[k].round(4).tolist()}"

    return _result("Property 3", margin, len(q) * draws, describe)


#: The workspace checks, by the name a claim gives each.
WORKSPACE_CHECKS: dict[str, Callable[[Workspace], NumericalResult]] = {
    "property-1": property_1,
    "property-2": property_2,
    "property-3": property_3,
}
