"""Properties 1-3 of the plant (Section II, eqs. (4)-(5)) proved, from ``controller/``'s code.

Property 1 (``Mx`` symmetric positive definite) on a region's workspace. The symmetry is an
exact identity (:func:`~verification.proofs._symbolic.vanishes`) of ``controller/``'s
``task_inertia`` evaluated on sympy symbols. A symmetric 2x2 matrix is positive definite iff
its trace and determinant are positive; both are proved so by branch-and-bound over boxes of
end-effector positions. On a box they are not taken from ``task_inertia``'s code in balls:
``J^-1`` by Cramer's rule and the products after it use each angle's sine and cosine several
times, and that natural extension (its mean-value form too) is wider than the range it encloses
by orders of magnitude on boxes of millimetres. They are sympy's reduction of that same code on
symbols, with the parameters the robot's doubles exactly, to a rational function of ``cos q2``
(:func:`inertia_invariants`), equal to it wherever ``Mx`` is defined (where the reduced
denominator of its entries is not 0, which each box checks too); ``cos q2`` over a box is
``controller/``'s own ``elbow_cosine`` in balls. The least eigenvalue ``2 det / (tr + sqrt(tr^2
- 4 det))`` is bounded on every box, and boxes are split until the bound is within a tolerance
of the least value seen at their centres: the bound the proof reports. A counter-point is
looked for with ``controller/``'s own code in balls (``inverse_kinematics``, ``task_inertia``)
at exact points.

Properties 2 and 3 are identities of ``controller/``'s ``task_inertia``, ``task_coriolis`` and
``regressor`` on sympy symbols: joint angles and rates, ``phi1``, ``phi2``, and the parameters
``m1, m2, l1, l2`` themselves, so that they hold for every such arm. ``Mx_dot`` is sympy's
derivative of ``controller/``'s ``Mx`` along ``qdot``. Where an identity fails, a counter-point
is certified by evaluating the same functions in balls at joint states drawn with a fixed seed
(``Mx_dot`` there as the slope of a jet).
"""

from __future__ import annotations

import dataclasses
import functools
import math
import time
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import sympy as sp
from flint import arb
from numpy.typing import NDArray

from controller import Robot, Scenario
from controller.robot import matvec
from verification.proofs._balls import (
    Jet,
    ball,
    ball_robot,
    leaf,
    lower_float,
    objects,
    precision,
    upper_float,
)
from verification.proofs._bisect import EVALUATION_ERRORS, MAX_BOXES, Examined, bisect
from verification.proofs._result import (
    NOT_PROVED,
    PROVED,
    REFUTED,
    Box,
    CounterPoint,
    Interval,
    Proof,
    ProofStatus,
)
from verification.proofs._symbolic import (
    Symbolic,
    evaluate_expression,
    expression,
    reduced,
    reduced_fraction,
    trig_variables,
    vanishes,
    where_nonzero,
)

Array = NDArray[np.float64]

#: Working precision of the plant's ball arithmetic, in bits: the product of two doubles is
#: exact, so that a counter-point's balls are as tight as its arithmetic allows.
PLANT_PRECISION = 128
#: Widest side, in m, of a box of end-effector positions that is not split further.
WORKSPACE_MIN_WIDTH = 1e-3
#: The relative width of the least eigenvalue's ball at which a box of the workspace is done.
EIGENVALUE_TOLERANCE = 0.2
#: Joint states at which a failed identity is looked at in balls: how many, and the seed.
IDENTITY_POINTS = 5
IDENTITY_SEED = 0


# -- Property 1: positive definiteness over the workspace, by branch-and-bound --------------


def inertia_terms(robot: Robot, x: Sequence[Any], elbow: int) -> tuple[Any, Any, Any]:
    """``(Mx11, det Mx, tr Mx)`` at the end-effector position ``x``, from ``controller/``'s code.

    ``x`` holds numbers, balls or jets; ``robot``'s parameters are used as they are (give it
    :func:`~verification.proofs._balls.ball_robot`'s balls for an outward-rounded evaluation).
    The joint angles are ``robot.inverse_kinematics`` on branch ``elbow``.
    """
    q = robot.inverse_kinematics(objects(list(x)), elbow)
    mx = robot.task_inertia(q)
    a, b, c, d = mx[0, 0], mx[0, 1], mx[1, 0], mx[1, 1]
    return a, a * d - b * c, a + d


@functools.lru_cache(maxsize=32)
def inertia_invariants(robot: Robot) -> tuple[sp.Expr, sp.Expr, sp.Expr]:
    """``(tr Mx, det Mx, D)`` of ``controller/``'s ``task_inertia``, reduced by sympy.

    The robot's parameters are its doubles, exactly; each is a rational function of
    ``sin q_k``, ``cos q_k`` (the variables of
    :func:`~verification.proofs._symbolic.trig_variables`), and ``Mx`` is defined where the
    product ``D`` of its entries' denominators is not 0, where the two invariants equal
    ``controller/``'s. For this arm they depend on ``q2`` only.
    """
    changes: dict[str, Any] = {name: Symbolic(float(getattr(robot, name))) for name in _PARAMETERS}
    exact = dataclasses.replace(robot, **changes)
    mx = _matrix(exact.task_inertia(_symbols(_ANGLES)))
    denominator = sp.Integer(1)
    for entry in mx:
        denominator = sp.lcm(denominator, reduced_fraction(entry, _ANGLES)[1])
    return (
        reduced(mx.trace(), _ANGLES),
        reduced(mx.det(method="berkowitz"), _ANGLES),
        sp.factor(denominator),
    )


def _trig_at(
    robot: Robot, x: Sequence[Any], elbow: int, needed: set[sp.Symbol]
) -> dict[sp.Symbol, Any]:
    """``sin q_k``, ``cos q_k`` at the position ``x``: ``cos q2`` is ``controller/``'s
    ``elbow_cosine`` and ``sin q2 = elbow sqrt(1 - cos^2 q2)`` (the branch ``q2 = elbow arccos``
    of its ``inverse_kinematics``); ``q1``, only if ``needed``, from ``inverse_kinematics``."""
    (s1, c1), (s2, c2) = trig_variables(_ANGLES)
    cosine: Any = robot.elbow_cosine(objects(list(x)))
    values: dict[sp.Symbol, Any] = {c2: cosine, s2: elbow * (1 - cosine * cosine).sqrt()}
    if needed & {s1, c1}:
        q1 = robot.inverse_kinematics(objects(list(x)), elbow)[0]
        values |= {s1: q1.sin(), c1: q1.cos()}
    return values


def _least_eigenvalue(trace: arb, det: arb) -> arb:
    """``2 det / (tr + sqrt(tr^2 - 4 det))``: the smaller root, without cancellation."""
    discriminant = (trace * trace - 4 * det).nonnegative_part()
    out: arb = 2 * det / (trace + discriminant.sqrt())
    return out


def _examine_inertia(robot: Robot, elbow: int, tolerance: float) -> Callable[[Array], Examined]:
    """Positive definiteness on a box, and a bound on the least eigenvalue that is refined
    (the box split) until it is within ``tolerance`` of the least value seen at a box's
    centre: the bound a global minimisation by branch-and-bound reports."""
    trace, det, denominator = inertia_invariants(robot)
    needed = trace.free_symbols | det.free_symbols | denominator.free_symbols
    balls = ball_robot(robot)
    seen = math.inf

    def least_on(x: Sequence[arb]) -> tuple[arb, arb, arb, arb]:
        values = _trig_at(balls, [Jet(v) for v in x], elbow, needed)
        t, d, w = (leaf(evaluate_expression(e, values)) for e in (trace, det, denominator))
        return t, d, w, _least_eigenvalue(t, d)

    def examine(box: Array) -> Examined:
        nonlocal seen
        t, d, w, least = least_on([ball(lo, hi) for lo, hi in box])
        if w.contains(0):
            reason = f"Mx may be undefined: its denominator in {w.str(radius=True)}"
            return Examined(False, reason=reason)
        if not (t.is_finite() and d.is_finite() and t > 0 and d > 0):
            reason = f"tr Mx in {t.str(radius=True)}, det Mx in {d.str(radius=True)}"
            return Examined(False, reason=reason)
        *_, at_centre = least_on([arb(float(lo + (hi - lo) / 2)) for lo, hi in box])
        seen = min(seen, upper_float(at_centre))
        bound = lower_float(least)
        return Examined(True, bound=bound, refine=bound < (1 - tolerance) * seen)

    return examine


def _point(names: Sequence[str], values: Sequence[float]) -> Box:
    return tuple(Interval(n, float(v), float(v)) for n, v in zip(names, values, strict=True))


def _candidates(box: Array) -> list[list[float]]:
    """The centre and the corners of a box, as doubles: points whose evaluation is exact."""
    corners = [[box[0, i], box[1, j]] for i in (0, 1) for j in (0, 1)]
    middle = [float(lo + (hi - lo) / 2) for lo, hi in box]
    return [middle, *corners]


def _refute_inertia(robot: Robot, elbow: int) -> Callable[[Array], CounterPoint | None]:
    """At the centre and corners of a box: a position no nonsingular configuration reaches, or
    one where ``controller/``'s own ``Mx`` (its code in balls, not the reduced invariants) has
    ``Mx11 <= 0`` or ``det Mx <= 0``."""
    balls = ball_robot(robot)

    def refute(box: Array) -> CounterPoint | None:
        for x in _candidates(box):
            where = _point(("x1", "x2"), x)
            point = [arb(v) for v in x]
            c2: Any = balls.elbow_cosine(objects(point))
            sine_squared = 1 - c2 * c2
            if sine_squared <= 0:
                return CounterPoint(
                    where,
                    "1 - cos^2 q2 = sin^2 q2 (no configuration reaches x where it is < 0; J = "
                    "dOmega/dq is singular, det J = l1 l2 sin q2 = 0, and Mx undefined where it "
                    "is 0)",
                    "> 0",
                    sine_squared.str(radius=True),
                )
            try:
                a, det, _ = inertia_terms(balls, [Jet(b) for b in point], elbow)
            except EVALUATION_ERRORS:
                continue
            for name, value in (("Mx11", leaf(a)), ("det Mx", leaf(det))):
                if value <= 0:
                    return CounterPoint(where, name, "> 0", value.str(radius=True))
        return None

    return refute


def prove_inertia(
    robot: Robot,
    bound: Sequence[float],
    elbow: int = 1,
    min_width: float = WORKSPACE_MIN_WIDTH,
    tolerance: float = EIGENVALUE_TOLERANCE,
    max_boxes: int = MAX_BOXES,
) -> Proof:
    """Property 1 on the workspace ``|x_i| <= bound_i``, configurations on branch ``elbow``.

    Parameters
    ----------
    robot
        The plant, as ``controller/`` models it (its parameters are taken as exact).
    bound
        The half-widths ``C_i`` of the box of end-effector positions, in m.
    elbow
        The branch of the inverse kinematics, ``+1`` or ``-1``.
    min_width
        The widest side, in m, of a box not split further.
    tolerance
        A box is split until its bound on the least eigenvalue is within this fraction of the
        least value seen at the boxes' centres (or it is at ``min_width``), so that the bound
        reported is that close to the least eigenvalue.
    max_boxes
        The budget of boxes.

    Returns
    -------
    Proof
        ``proved`` with ``bound`` a lower bound of ``Mx``'s least eigenvalue in kg; ``refuted``
        at a position where no nonsingular configuration exists or ``Mx`` is not positive; or
        ``not proved`` with the box where the branch-and-bound stuck.
    """
    start = time.perf_counter()
    symmetry = _symmetry(robot)
    region = tuple(Interval(f"x{i + 1}", -float(c), float(c)) for i, c in enumerate(bound))
    box = np.array([[-float(c), float(c)] for c in bound])
    with precision(PLANT_PRECISION):
        search = bisect(
            [box],
            _examine_inertia(robot, elbow, tolerance),
            _refute_inertia(robot, elbow),
            min_width,
            max_boxes=max_boxes,
        )
    status: ProofStatus = search.status
    counterpoint = search.counterpoint
    if status == PROVED and symmetry.status != PROVED:
        status, counterpoint = symmetry.status, symmetry.counterpoint
    stuck = None
    if status == NOT_PROVED and search.box is not None:
        stuck = tuple(
            Interval(name, float(lo), float(hi))
            for name, (lo, hi) in zip(("x1", "x2"), search.box, strict=True)
        )
    if status == PROVED:
        detail = (
            f"{symmetry.detail}; tr Mx > 0 and det Mx > 0 on every box of the workspace on "
            f"elbow branch {elbow:+d}, so the least eigenvalue is >= {search.bound:.6g} kg; "
            "widths in m"
        )
    elif status == REFUTED:
        detail = "a position of the workspace where Mx is not symmetric positive definite"
    else:
        detail = search.reason or symmetry.detail
    return Proof(
        "Property 1: Mx = J^-T M J^-1 symmetric positive definite",
        status,
        region,
        "sympy identity (symmetry) and sympy-reduced tr Mx, det Mx of controller's task_inertia; "
        "branch-and-bound of tr > 0, det > 0 in arb balls through controller's elbow_cosine",
        search.boxes,
        min_width,
        time.perf_counter() - start,
        detail,
        counterpoint=counterpoint if status == REFUTED else None,
        stuck=stuck,
        bound=search.bound if status == PROVED else None,
    )


def prove_property_1(scenario: Scenario, min_width: float = WORKSPACE_MIN_WIDTH) -> Proof:
    """Property 1 on ``scenario``'s workspace: the box ``|x_i| <= C_i`` of its constraint's
    bound, on its elbow branch (the region :func:`verification.properties.workspace` samples)."""
    return prove_inertia(
        scenario.robot, scenario.constraint.bound().tolist(), scenario.elbow, min_width
    )


# -- Properties 2 and 3, and the symmetry of Mx, as identities ------------------------------

_ANGLES = sp.symbols("q1 q2", real=True)
_RATES = sp.symbols("qdot1 qdot2", real=True)
_PHI1 = sp.symbols("phi1_1 phi1_2", real=True)
_PHI2 = sp.symbols("phi2_1 phi2_2", real=True)
_PARAMETERS = dict(zip(("m1", "m2", "l1", "l2"), sp.symbols("m1 m2 l1 l2", real=True), strict=True))


def _symbols(values: Sequence[sp.Symbol]) -> NDArray[Any]:
    return objects([Symbolic(v) for v in values])


def symbolic_robot(robot: Robot) -> Robot:
    """``robot`` (its class, any subclass) with its masses and lengths sympy symbols."""
    changes: dict[str, Any] = {name: Symbolic(s) for name, s in _PARAMETERS.items()}
    return dataclasses.replace(robot, **changes)


def _matrix(values: Any) -> sp.Matrix:
    return sp.Matrix(2, 2, lambda i, j: expression(values[i, j]))


def _joint_draws(count: int, seed: int) -> list[dict[str, NDArray[np.float64]]]:
    """Joint states away from the singularities, with rates and ``phi1``, ``phi2``."""
    rng = np.random.default_rng(seed)
    return [
        {
            "q": np.array([rng.uniform(-np.pi, np.pi), rng.uniform(0.3, np.pi - 0.3)]),
            "qdot": rng.standard_normal(2),
            "phi1": rng.standard_normal(2),
            "phi2": rng.standard_normal(2),
        }
        for _ in range(count)
    ]


def _state_box(state: dict[str, NDArray[np.float64]], keys: Sequence[str]) -> Box:
    names = {"q": "q", "qdot": "qdot", "phi1": "phi1_", "phi2": "phi2_"}
    return tuple(
        Interval(f"{names[k]}{i + 1}", float(v), float(v))
        for k in keys
        for i, v in enumerate(state[k])
    )


def _certify(
    robot: Robot,
    residual: Callable[[Robot, dict[str, NDArray[Any]]], Sequence[Any]],
    keys: Sequence[str],
    quantity: str,
) -> CounterPoint | None:
    """A joint state where some component of ``residual``'s balls excludes 0, if one is found."""
    with precision(PLANT_PRECISION):
        balls = ball_robot(robot)
        for state in _joint_draws(IDENTITY_POINTS, IDENTITY_SEED):
            arbs = {k: objects([arb(float(v)) for v in state[k]]) for k in keys}
            for k, value in enumerate(residual(balls, arbs)):
                ball_ = leaf(value)
                if not ball_.contains(0):
                    return CounterPoint(
                        _state_box(state, keys),
                        f"{quantity}, component {k + 1}",
                        "= 0",
                        ball_.str(radius=True),
                    )
    return None


def _identity_proof(
    robot: Robot,
    claim: str,
    residual_expr: Callable[[Robot], sp.Matrix],
    residual_balls: Callable[[Robot, dict[str, NDArray[Any]]], Sequence[Any]],
    keys: Sequence[str],
    quantity: str,
    region: Box,
) -> Proof:
    start = time.perf_counter()
    method = (
        "sympy identity of controller's functions on symbols (Groebner basis of sin^2 + cos^2 = 1)"
    )
    status: ProofStatus = PROVED
    detail, counterpoint = "", None
    decided = _vanishing(_canonical(robot), residual_expr)
    if isinstance(decided, str):
        status, detail = NOT_PROVED, decided
    else:
        zero, denominators = decided
        status = PROVED if zero else NOT_PROVED
        detail = (
            f"{quantity} = 0 identically, for every m1, m2, l1, l2, {where_nonzero(denominators)}"
        )
        if status != PROVED:
            counterpoint = _certify(robot, residual_balls, keys, quantity)
            status = REFUTED if counterpoint is not None else NOT_PROVED
            detail = f"{quantity} is not identically 0" + (
                "" if counterpoint else f" (no counter-point certified at {IDENTITY_POINTS} states)"
            )
    return Proof(
        claim,
        status,
        region,
        method,
        1,
        None,
        time.perf_counter() - start,
        detail,
        counterpoint=counterpoint,
    )


def _canonical(robot: Robot) -> Robot:
    """``robot`` with unit parameters: the key of an identity whose parameters are symbols."""
    return dataclasses.replace(robot, m1=1.0, m2=1.0, l1=1.0, l2=1.0)


@functools.lru_cache(maxsize=32)
def _vanishing(
    robot: Robot, residual_expr: Callable[[Robot], sp.Matrix]
) -> tuple[bool, tuple[sp.Expr, ...]] | str:
    """Whether every entry of ``residual_expr`` on ``robot``'s class with symbolic parameters
    vanishes, with the denominators where it may not be defined; or why it cannot be formed."""
    try:
        residual = residual_expr(symbolic_robot(robot))
    except ValueError as error:
        return str(error)
    found = [vanishes(entry, _ANGLES) for entry in residual]
    return all(zero for zero, _ in found), tuple(d for _, d in found)


def _joint_region(*groups: Sequence[sp.Symbol]) -> Box:
    return tuple(Interval.real_line(str(s)) for group in groups for s in group)


def _asymmetry_expr(robot: Robot) -> sp.Matrix:
    mx = _matrix(robot.task_inertia(_symbols(_ANGLES)))
    return sp.Matrix([mx[0, 1] - mx[1, 0]])


def _asymmetry_balls(robot: Robot, state: dict[str, NDArray[Any]]) -> list[Any]:
    mx = robot.task_inertia(state["q"])
    return [mx[0, 1] - mx[1, 0]]


@functools.lru_cache(maxsize=32)
def _symmetry(robot: Robot) -> Proof:
    return _identity_proof(
        robot,
        "Mx symmetric",
        _asymmetry_expr,
        _asymmetry_balls,
        ("q",),
        "Mx12 - Mx21",
        _joint_region(_ANGLES),
    )


def _skew_expr(robot: Robot) -> sp.Matrix:
    q, qdot = _symbols(_ANGLES), _symbols(_RATES)
    mx = _matrix(robot.task_inertia(q))
    mx_dot = sum((mx.diff(a) * r for a, r in zip(_ANGLES, _RATES, strict=True)), sp.zeros(2, 2))
    s = mx_dot - 2 * _matrix(robot.task_coriolis(q, qdot))
    excess = s + s.T
    return sp.Matrix([excess[0, 0], excess[0, 1], excess[1, 1]])


def _skew_balls(robot: Robot, state: dict[str, NDArray[Any]]) -> list[Any]:
    """``S + S^T`` with ``Mx_dot`` the slope of ``Mx`` along ``qdot`` (a jet of ``q``)."""
    q = objects([Jet(a, [r]) for a, r in zip(state["q"], state["qdot"], strict=True)])
    mx = robot.task_inertia(q)
    cx = robot.task_coriolis(state["q"], state["qdot"])
    s = [[mx[i, j].slopes[0] - 2 * cx[i, j] for j in (0, 1)] for i in (0, 1)]
    return [2 * s[0][0], s[0][1] + s[1][0], 2 * s[1][1]]


def prove_property_2(robot: Robot) -> Proof:
    """Property 2: ``S = Mx_dot - 2 Cx`` skew-symmetric, ``S + S^T = 0``, as an identity.

    ``Mx_dot`` is the derivative of ``controller/``'s ``Mx(q)`` along the joint rates, and
    ``Cx`` is ``controller/``'s, both of ``robot``'s class on sympy symbols.
    """
    return _identity_proof(
        robot,
        "Property 2: Mx_dot - 2 Cx skew-symmetric",
        _skew_expr,
        _skew_balls,
        ("q", "qdot"),
        "Mx_dot - 2 Cx + (Mx_dot - 2 Cx)^T",
        _joint_region(_ANGLES, _RATES),
    )


def _parameterisation_expr(robot: Robot) -> sp.Matrix:
    q, qdot = _symbols(_ANGLES), _symbols(_RATES)
    phi1, phi2 = _symbols(_PHI1), _symbols(_PHI2)
    psi = _matrix(robot.regressor(phi1, phi2, q, qdot))
    theta = (_PARAMETERS["m1"], _PARAMETERS["m2"])
    if psi.free_symbols & set(theta):
        raise ValueError("the regressor psi depends on theta = (m1, m2): (5) is not linear in it")
    left = _matrix(robot.task_inertia(q)) * sp.Matrix(_PHI1)
    left += _matrix(robot.task_coriolis(q, qdot)) * sp.Matrix(_PHI2)
    out: sp.Matrix = left - psi * sp.Matrix(theta)
    return out


def _parameterisation_balls(robot: Robot, state: dict[str, NDArray[Any]]) -> list[Any]:
    q, qdot, phi1, phi2 = state["q"], state["qdot"], state["phi1"], state["phi2"]
    left: Any = matvec(robot.task_inertia(q), phi1) + matvec(robot.task_coriolis(q, qdot), phi2)
    theta = objects([robot.m1, robot.m2])
    return list(left - matvec(robot.regressor(phi1, phi2, q, qdot), theta))


def prove_property_3(robot: Robot) -> Proof:
    """Property 3, (5): ``Mx phi1 + Cx phi2 = psi(phi1, phi2, x, xdot) theta``, as an identity.

    For every ``phi1, phi2`` and every ``theta = (m1, m2)`` (symbols), with ``Gx = Fx = 0``
    (the arm of (39) moves in a horizontal plane without friction); ``psi`` must not depend
    on ``theta``.
    """
    return _identity_proof(
        robot,
        "Property 3: Mx phi1 + Cx phi2 = psi(phi1, phi2, x, xdot) theta, (5)",
        _parameterisation_expr,
        _parameterisation_balls,
        ("q", "qdot", "phi1", "phi2"),
        "Mx phi1 + Cx phi2 - psi theta",
        _joint_region(_ANGLES, _RATES, _PHI1, _PHI2),
    )
