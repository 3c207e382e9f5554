"""The steps (19)-(32) of the proof of Theorem 1, proved pointwise from ``controller/``'s code.

Each step is a statement about one state of the closed loop. Here it is decided for every
state at once: ``controller/``'s functions (the design's ``V1``, slope and coupling,
``blf.stabilising_function``, ``blf.task_force``, ``blf.adaptation_rate``, the robot's
``Mx``, ``Cx``, ``psi`` and joint dynamics) evaluated on sympy symbols, each axis on each side
of ``z_i = 0`` (the code's branches decided on the side's domain):

- (19): ``d/dt V1 = sum_i w_i (z_dot_i - z_i k_dot_i / k_i)``, ``w = dV1/dz``, by the chain rule
  through ``z`` and both limits: an identity.
- (20): ``alpha_i`` and ``d alpha_i / d z_i`` (sympy's derivative of
  ``blf.stabilising_function``, and ``blf.stabilising_function_dz``) are polynomials in
  ``z_i`` on each side whose values at ``z_i = 0`` agree: ``alpha`` is C1 there.
- (21): ``S + k_dot / k > 0``: ``S^2 - (k_dot / k)^2`` is the other ratio squared plus
  ``lambda`` (an identity), positive, and ``S >= 0``.
- (22): with ``z_dot = v + alpha - xd_dot``, ``V1_dot + rho - w v = -sum_i xi_i E'(xi_i) (S_i
  + k_dot_i / k_i)`` (an identity), ``<= 0`` by Lemma 1's premise ``xi E' > 0``
  (:func:`~verification.proofs._shapes.prove_shape`) and (21).
- (27): ``d/dt (1/2 v^T Mx v) = v^T (f - psi(alpha_dot, alpha, x, xdot) theta)`` along the
  plant (1) driven by ``tau = J^T f``: an identity in the joint state, ``f``, ``alpha`` and
  ``alpha_dot`` (the rest of ``V2_dot`` adds ``V1_dot`` and ``theta_tilde^T Gamma^-1
  theta_hat_dot`` term by term).
- (32): with (27), (22), ``f`` of (29) and the law's ``theta_hat_dot``, ``V2_dot + rho + v^T Kv
  v`` minus the sum of (22) must vanish identically. Where it does not (the printed law leaves
  ``2 v^T psi theta_tilde``), a counter-state is certified: ``controller/``'s closed loop in
  balls at an exact state of the scenario, where the ball of ``V2_dot + rho + v^T Kv v``
  (by the proved identities (19), (27)) lies above 0.

The plant receives ``f`` unsaturated: a scenario with a torque limit is outside these steps.
Derivation: docs/explanation/proofs.md.
"""

from __future__ import annotations

import functools
import itertools
import time
from collections.abc import Sequence
from typing import Any

import numpy as np
import sympy as sp
from flint import arb
from numpy.typing import NDArray

from controller import Robot, Scenario, blf
from controller.blf import AdaptationLaw, BarrierLimits, Gains
from controller.closed_loop import evaluate
from controller.designs import DEFAULT, DESIGNS, Design, design_of
from controller.robot import matvec
from verification.proofs._balls import Jet, ball_robot, leaf, objects, precision
from verification.proofs._plant import PLANT_PRECISION, _canonical, _matrix, symbolic_robot
from verification.proofs._result import (
    NOT_PROVED,
    PROVED,
    REFUTED,
    CounterPoint,
    Interval,
    Proof,
    ProofStatus,
)
from verification.proofs._shapes import prove_shape
from verification.proofs._symbolic import Symbolic, evaluate_expression, expression, vanishes

Array = NDArray[np.float64]

#: The steps proved here, in the paper's order.
STEPS = ("(19)", "(20)", "(21)", "(22)", "(27)", "(32)")

#: The counter-state of a failing (32): each ``z_i`` this share of its active limit below 0,
#: ``v`` this velocity error (m/s), and ``theta_tilde = c psi^T v`` with ``2 c |psi^T v|^2``
#: this many times the size of the sum (22) makes negative, plus one.
COUNTER_SHARE = 0.25
COUNTER_V = (0.5, -0.5)
COUNTER_DOMINANCE = 10.0

_AXES = ("1", "2")


def _symbols(name: str, **assumptions: bool) -> list[sp.Symbol]:
    return [sp.Symbol(f"{name}{a}", **assumptions) for a in _AXES]


_Z = _symbols("z", real=True)
_Z_DOT = _symbols("zdot", real=True)
_KA, _KB = _symbols("ka", positive=True), _symbols("kb", positive=True)
_KA_DOT, _KB_DOT = _symbols("kadot", real=True), _symbols("kbdot", real=True)
_XD_DOT, _V = _symbols("xddot", real=True), _symbols("v", real=True)
_KZ, _KV, _GAMMA = (_symbols(n, positive=True) for n in ("kappaz", "kappav", "Gamma"))
_THETA, _THETA_HAT = _symbols("theta", real=True), _symbols("thetahat", real=True)
_LAMBDA = sp.Symbol("lambda", positive=True)
_XI = sp.Symbol("xi", real=True)
_PSI = [[sp.Symbol(f"psi{i}{j}", real=True) for j in _AXES] for i in _AXES]

#: The region of the per-axis steps: every state, limit and gain the proof admits.
STEP_REGION = (
    Interval("xi_i", -1.0, 1.0, True, True),
    Interval("k_a_i, k_b_i, kappa_z_i, kappa_v_i, Gamma_i, lambda", 0.0, float("inf"), True, True),
    Interval.real_line("z_dot_i, k_a_dot_i, k_b_dot_i, xd_dot_i, v_i, theta, theta_hat, psi"),
)


def _vector(values: Sequence[Any]) -> NDArray[Any]:
    return objects([Symbolic(v) for v in values])


def _limits() -> BarrierLimits:
    ka, kb = _vector(_KA), _vector(_KB)
    zero = _vector([0, 0])
    return BarrierLimits(ka, kb, _vector(_KA_DOT), _vector(_KB_DOT), zero, zero)


def _gains() -> Gains:
    return Gains(
        lam=Symbolic(_LAMBDA),  # type: ignore[arg-type]
        Gamma=tuple(Symbolic(g) for g in _GAMMA),  # type: ignore[arg-type]
        Kv=tuple(Symbolic(k) for k in _KV),  # type: ignore[arg-type]
        Kz=tuple(Symbolic(k) for k in _KZ),  # type: ignore[arg-type]
    )


def _sides(positive: Sequence[bool]) -> NDArray[Any]:
    """``z`` on the side ``positive[i]`` of 0, each a symbol with that half-line as domain."""
    return objects(
        [
            Symbolic(z, (z, sp.Interval.open(0, sp.oo) if up else sp.Interval(-sp.oo, 0)))
            for z, up in zip(_Z, positive, strict=True)
        ]
    )


def _list(values: Any) -> list[sp.Expr]:
    return [expression(v) for v in np.asarray(values, dtype=object).reshape(-1)]


@functools.lru_cache(maxsize=16)
def _energy(design: Design, up: bool) -> sp.Expr:
    """The design's ``E(xi)`` on one side of 0 (a symbol of ``(0, 1)`` or ``(-1, 0]``)."""
    side = sp.Interval.open(0, 1) if up else sp.Interval.Lopen(-1, 0)
    return expression(design.shape(objects([Symbolic(_XI, (_XI, side))]))[0])


class _Terms:
    """Every per-axis term of Section III on one choice of sides, from ``controller/``."""

    def __init__(self, design: Design, positive: Sequence[bool]) -> None:
        z, limits, gains = _sides(positive), _limits(), _gains()
        xi = design.barrier_variable(z, limits)
        self.v1 = sum(
            _energy(design, up).subs(_XI, x) for up, x in zip(positive, _list(xi), strict=True)
        )
        k, k_dot = design.active_limit(z, limits)
        self.k, self.k_dot = _list(k), _list(k_dot)
        self.w = _list(design.slope(z, limits))
        self.xi = _list(xi)
        self.alpha = _list(blf.stabilising_function(z, limits, _vector(_XD_DOT), gains))
        self.s = _list(blf.damping_rate(limits, gains.lam))
        kz = np.asarray(gains.Kz, dtype=object)
        self.rho = _list(design.dissipation(objects([Symbolic(x) for x in self.xi]), kz))
        self.e_slope = _list(design.shape_slope(objects([Symbolic(x) for x in self.xi])))
        self.g = design.coupling(z, limits)
        self.gains = gains

    def v1_rate(self, z_dot: Sequence[sp.Expr]) -> sp.Expr:
        """(19)'s right-hand side."""
        return sum(
            w * (zd - z * kd / k)
            for w, zd, z, kd, k in zip(self.w, z_dot, _Z, self.k_dot, self.k, strict=True)
        )

    def share(self) -> sp.Expr:
        """``-sum_i xi_i E'(xi_i) (S_i + k_dot_i / k_i)``: what (22) leaves, ``<= 0``."""
        return -sum(
            x * e * (s + kd / k)
            for x, e, s, kd, k in zip(
                self.xi, self.e_slope, self.s, self.k_dot, self.k, strict=True
            )
        )


def _zero(expr: sp.Expr) -> bool:
    return bool(sp.simplify(sp.cancel(sp.together(expr))) == 0)


def _per_sides(design: Design, residual: Any) -> tuple[ProofStatus, str, CounterPoint | None]:
    """Whether ``residual(terms)`` vanishes identically on each of the four choices of sides;
    where it does not, a certified point (:func:`_witness`) refutes it."""
    for positive in itertools.product((True, False), repeat=2):
        try:
            terms = _Terms(design, positive)
            value = residual(terms)
        except (ArithmeticError, TypeError, ValueError) as error:
            return NOT_PROVED, f"the code is not one expression on a side: {error}", None
        if not _zero(value):
            sides = ", ".join(f"z{i + 1} {'>' if up else '<='} 0" for i, up in enumerate(positive))
            detail = f"not identically 0 where {sides}: {sp.simplify(value)}"
            found = _witness(value, positive)
            return (REFUTED if found else NOT_PROVED), detail, found
    return PROVED, "identically 0 on each side of z_i = 0 of each axis", None


def _witness(value: sp.Expr, positive: Sequence[bool]) -> CounterPoint | None:
    """The residual in balls at one exact point of its sides: ``z_i = +-1/2``, the limits 1,
    every other symbol ``k / 8`` for the ``k``-th (a positive number, as its domain asks)."""
    point: dict[sp.Symbol, float] = {}
    for k, symbol in enumerate(sorted(value.free_symbols, key=str)):
        point[symbol] = (k + 1) / 8
    point |= {z: 0.5 if up else -0.5 for z, up in zip(_Z, positive, strict=True)}
    point |= {k: 1.0 for k in _KA + _KB}
    with precision(PLANT_PRECISION):
        try:
            enclosure = leaf(evaluate_expression(value, {s: arb(v) for s, v in point.items()}))
        except (ArithmeticError, TypeError, ValueError):
            return None
    if enclosure.contains(0):
        return None
    where = tuple(Interval(str(s), v, v) for s, v in sorted(point.items(), key=lambda i: str(i[0])))
    return CounterPoint(where, "the residual", "= 0", enclosure.str(radius=True))


def _rate_residual(terms: _Terms) -> sp.Expr:
    chain = sum(sp.diff(terms.v1, z) * zd for z, zd in zip(_Z, _Z_DOT, strict=True))
    chain += sum(
        sp.diff(terms.v1, k) * kd for k, kd in zip(_KA + _KB, _KA_DOT + _KB_DOT, strict=True)
    )
    return chain - terms.v1_rate(_Z_DOT)


def _smooth_alpha() -> tuple[ProofStatus, str, CounterPoint | None]:
    """(20): ``alpha`` C1 at ``z_i = 0``, from its two sides' expressions."""
    above, below = (_Terms(DESIGNS[DEFAULT], (up, up)) for up in (True, False))
    limits, gains = _limits(), _gains()
    for i, z in enumerate(_Z):
        sides = []
        for terms, up in ((above, True), (below, False)):
            alpha = terms.alpha[i]
            coded = _list(blf.stabilising_function_dz(_sides((up, up)), limits, gains))[i]
            if not (alpha.is_polynomial(z) and _zero(sp.diff(alpha, z) - coded)):
                why = f"alpha_{i + 1} is not a polynomial in z_{i + 1} whose slope is coded"
                return NOT_PROVED, why, None
            sides.append((alpha.subs(z, 0), coded.subs(z, 0)))
        (a, da), (b, db) = sides
        for jump in (a - b, da - db):
            if not _zero(jump):
                found = _witness(jump, (True, True))
                why = f"alpha_{i + 1} or its slope jumps at z_{i + 1} = 0 by {sp.simplify(jump)}"
                return (REFUTED if found else NOT_PROVED), why, found
    return (
        PROVED,
        "on each side alpha_i is a polynomial in z_i, its slope is blf.stabilising_function_dz, "
        "and both agree at z_i = 0 (alpha = xd_dot, d alpha/dz = -S)",
        None,
    )


@functools.cache
def _damping_proof() -> tuple[ProofStatus, str]:
    """(21) on each side: ``S^2 - r^2`` positive (an expression sympy's assumptions decide)
    and ``S >= 0``, so ``S > |r| >= -r``."""
    for positive in itertools.product((True, False), repeat=2):
        terms = _Terms(DESIGNS[DEFAULT], positive)  # S of (20) is one for every design
        for s, kd, k in zip(terms.s, terms.k_dot, terms.k, strict=True):
            rest = sp.simplify(s**2 - (kd / k) ** 2)
            if not (rest.is_positive and s.is_nonnegative):
                return NOT_PROVED, f"S^2 - (k_dot/k)^2 = {rest}: sympy cannot decide its sign"
    return PROVED, "S^2 - (k_dot/k)^2 = (the other limit's k_dot/k)^2 + lambda > 0 and S >= 0"


def _dissipation_residual(terms: _Terms) -> sp.Expr:
    z_dot = [v + a - xd for v, a, xd in zip(_V, terms.alpha, _XD_DOT, strict=True)]
    rate = terms.v1_rate(z_dot)
    cross = sum(w * v for w, v in zip(terms.w, _V, strict=True))
    return rate + sum(terms.rho) - cross - terms.share()


@functools.lru_cache(maxsize=8)
def _kinetic(robot: Robot) -> tuple[ProofStatus, str]:
    """(27)'s kinetic part, as an identity of ``robot``'s class on symbols."""
    q = sp.symbols("q1 q2", real=True)
    qdot = sp.symbols("qdot1 qdot2", real=True)
    alpha, alpha_dot, f = (sp.symbols(f"{n}1 {n}2", real=True) for n in ("a", "adot", "f"))
    arm = symbolic_robot(robot)
    qs, rates = _vector(q), _vector(qdot)
    jac = _matrix(arm.jacobian(qs))
    mx = _matrix(arm.task_inertia(qs))
    mx_dot = sum((mx.diff(a) * r for a, r in zip(q, qdot, strict=True)), sp.zeros(2, 2))
    tau = matvec(np.swapaxes(arm.jacobian(qs), -1, -2), _vector(f))
    qddot = sp.Matrix(_list(arm.joint_acceleration(qs, rates, tau)))
    xdot = jac * sp.Matrix(qdot)
    xddot = jac * qddot + _matrix(arm.jacobian_dot(qs, rates)) * sp.Matrix(qdot)
    v = xdot - sp.Matrix(alpha)
    psi = _matrix(arm.regressor(_vector(alpha_dot), _vector(alpha), qs, rates))
    theta = sp.Matrix([arm.m1.expr, arm.m2.expr])  # type: ignore[attr-defined]
    rate = (v.T * mx * (xddot - sp.Matrix(alpha_dot)) + v.T * mx_dot * v / 2)[0, 0]
    claimed = (v.T * (sp.Matrix(f) - psi * theta))[0, 0]
    zero, denominator = vanishes(rate - claimed, q)
    if not zero:
        return NOT_PROVED, "d/dt (v^T Mx v / 2) - v^T (f - psi theta) is not identically 0"
    return PROVED, f"identically 0 wherever {denominator} is nonzero"


def _closing_residual(law: AdaptationLaw) -> Any:
    def residual(terms: _Terms) -> sp.Expr:
        gains = terms.gains
        psi = np.empty((2, 2), dtype=object)
        for (i, j), p in np.ndenumerate(np.array(_PSI, dtype=object)):
            psi[i, j] = Symbolic(p)
        v, theta_hat = _vector(_V), _vector(_THETA_HAT)
        f = _list(blf.task_force(v, psi, theta_hat, terms.g, gains))
        theta_hat_dot = _list(blf.adaptation_rate(law, gains, psi, v))
        psi_theta = _list(matvec(psi, _vector(_THETA)))
        z_dot = [vi + a - xd for vi, a, xd in zip(_V, terms.alpha, _XD_DOT, strict=True)]
        v2_rate = sum(vi * (fi - p) for vi, fi, p in zip(_V, f, psi_theta, strict=True))
        v2_rate += sum(
            (th - t) * d / g
            for th, t, d, g in zip(_THETA_HAT, _THETA, theta_hat_dot, _GAMMA, strict=True)
        )
        v2_rate += terms.v1_rate(z_dot)
        damping = sum(k * vi**2 for k, vi in zip(_KV, _V, strict=True))
        return v2_rate + sum(terms.rho) + damping - terms.share()

    return residual


def _counter_state(scenario: Scenario, design: Design) -> CounterPoint | None:
    """A state of ``scenario`` where ``V2_dot + rho + v^T Kv v`` is certified above 0.

    At ``t = 0``, each ``z_i`` :data:`COUNTER_SHARE` of its limit below 0, ``v`` =
    :data:`COUNTER_V` and ``theta_tilde = c psi^T v`` (doubles; the state is then exact), the
    closed loop of ``controller/`` is evaluated in balls and ``V2_dot`` formed by (27), (19).
    """
    robot = scenario.robot
    t = np.array(0.0)
    reference, constraint = scenario.signals_at(np.array([0.0]))
    limits = design.limits(scenario, constraint, reference)
    x = reference.xd[0] - COUNTER_SHARE * limits.k_a[0]
    q = robot.inverse_kinematics(x, scenario.elbow)
    probe = evaluate(scenario, t, q, np.zeros(2), robot.theta)
    qdot = np.linalg.solve(robot.jacobian(q), probe.alpha + np.asarray(COUNTER_V))
    probe = evaluate(scenario, t, q, qdot, robot.theta)
    push = probe.psi.T @ probe.v
    share = abs(float(np.sum(design.dissipation(probe.xi, np.asarray(scenario.gains.Kz)))))
    c = (COUNTER_DOMINANCE * (share + 1.0)) / (2.0 * float(push @ push))
    theta_hat = robot.theta + c * push
    with precision(PLANT_PRECISION):
        quantity = _balls_quantity(scenario, design, q, qdot, theta_hat)
    if not quantity > 0:
        return None
    names = ("q1", "q2", "qdot1", "qdot2", "theta_hat1", "theta_hat2")
    values = [*q, *qdot, *theta_hat]
    state = [Interval(n, float(v), float(v)) for n, v in zip(names, values, strict=True)]
    where = (Interval("t", 0.0, 0.0), *state)
    return CounterPoint(
        where,
        "V2_dot + rho + v^T Kv v (by the identities (27), (19), in balls)",
        "<= 0",
        quantity.str(radius=True),
    )


def _balls_quantity(
    scenario: Scenario, design: Design, q: Array, qdot: Array, theta_hat: Array
) -> arb:
    """``V2_dot + rho + v^T Kv v`` in balls at one state at ``t = 0``.

    The signals are ``controller/``'s functions in the order :func:`controller.closed_loop.
    evaluate` calls them, on the robot with exact ball parameters (a scenario cannot hold
    one); the reference and limits are the doubles ``controller/`` computes at ``t = 0``.
    """
    robot, gains = ball_robot(scenario.robot), scenario.gains
    law = blf.law_named(scenario.law)
    q_, qdot_, theta_hat_ = (
        objects([Jet(arb(float(v))) for v in values]) for values in (q, qdot, theta_hat)
    )
    reference, constraint = scenario.signals_at(np.array([0.0]))
    reference, constraint = _first_sample(reference), _first_sample(constraint)
    limits = design.limits(scenario, constraint, reference)
    jac = robot.jacobian(q_)
    xdot = matvec(jac, qdot_)
    z = robot.forward_kinematics(q_) - reference.xd
    z_dot = xdot - reference.xd_dot
    alpha = blf.stabilising_function(z, limits, reference.xd_dot, gains)
    alpha_dot = blf.stabilising_function_rate(z, z_dot, limits, reference.xd_ddot, gains)
    v = xdot - alpha
    psi = robot.regressor(alpha_dot, alpha, q_, qdot_)
    f = blf.task_force(v, psi, theta_hat_, design.coupling(z, limits), gains)
    theta_hat_dot = blf.adaptation_rate(law, gains, psi, v)
    k, k_dot = design.active_limit(z, limits)
    theta = objects([robot.m1, robot.m2])
    v1_rate = np.sum(design.slope(z, limits) * (z_dot - z * k_dot / k))
    v2_rate = np.sum(v * (f - matvec(psi, theta)))
    v2_rate += np.sum((theta_hat_ - theta) * theta_hat_dot / np.asarray(gains.Gamma))
    v2_rate += v1_rate
    rho = np.sum(design.dissipation(design.barrier_variable(z, limits), np.asarray(gains.Kz)))
    damping = np.sum(np.asarray(gains.Kv) * v * v)
    return leaf(v2_rate + rho + damping)


def _first_sample(sample: Any) -> Any:
    """A sample of one time as a sample of values (its arrays' first rows)."""
    import dataclasses

    return dataclasses.replace(
        sample, **{f.name: getattr(sample, f.name)[0] for f in dataclasses.fields(sample)}
    )


def prove_step(step: str, scenario: Scenario, design: Design | None = None) -> Proof:
    """Step ``step`` (one of :data:`STEPS`) of the proof, for ``scenario``'s law and design.

    (19)-(27) do not depend on the law; (32) does. A step that fails is refuted with a
    certified counter-state of ``scenario`` where one is found. ``design`` replaces the
    scenario's (one that no registry offers, say).

    Raises
    ------
    ValueError
        For a step not in :data:`STEPS`, or a scenario whose torque is cut to a limit.
    """
    if step not in STEPS:
        raise ValueError(f"unknown step {step!r}; the steps proved: {', '.join(STEPS)}")
    if scenario.torque_limit is not None:
        raise ValueError(
            f"the scenario cuts the torque to {scenario.torque_limit} N m: the steps "
            "assume the plant receives the law's torque"
        )
    start = time.perf_counter()
    design = design or design_of(scenario)
    status, detail, counterpoint = _decide(step, design, scenario)
    return Proof(
        f"step {step} of the proof, design {design.name}, law {scenario.law}",
        status,
        STEP_REGION,
        "sympy identity of controller's functions on symbols, each side of z_i = 0; signs from "
        "sympy's assumptions and Lemma 1's premises",
        1,
        None,
        time.perf_counter() - start,
        detail,
        counterpoint=counterpoint,
    )


def _decide(
    step: str, design: Design, scenario: Scenario
) -> tuple[ProofStatus, str, CounterPoint | None]:
    if step == "(19)":
        status, detail, found = _rate(design)
        return status, f"dV1/dt by the chain rule - (19): {detail}", found
    if step == "(20)":
        return _smooth_alpha()
    if step == "(21)":
        return (*_damping_proof(), None)
    if step == "(27)":
        status, detail = _kinetic(_canonical(scenario.robot))
        return status, f"d/dt (v^T Mx v / 2) - v^T (f - psi theta), along (1): {detail}", None
    if step == "(22)":
        return _dissipation(design)
    law = blf.law_named(scenario.law)
    status, detail, _ = _closing(design, law)
    if status == PROVED:
        below, why, _ = _dissipation(design)
        if below != PROVED:
            return NOT_PROVED, f"{detail}, but the sum (22) leaves is not proved <= 0: {why}", None
        return PROVED, f"{detail}: V2_dot + rho + v^T Kv v is the sum (22) leaves, <= 0", None
    found = _counter_state(scenario, design)
    return (REFUTED if found else NOT_PROVED), detail, found


_Decided = tuple[ProofStatus, str, CounterPoint | None]


@functools.lru_cache(maxsize=16)
def _rate(design: Design) -> _Decided:
    return _per_sides(design, _rate_residual)


@functools.lru_cache(maxsize=16)
def _dissipation(design: Design) -> _Decided:
    status, detail, found = _per_sides(design, _dissipation_residual)
    if status != PROVED:
        return status, f"V1_dot + rho - w v + sum xi E'(xi) (S + k_dot/k): {detail}", found
    signs = prove_shape(design)[1]
    damping, why = _damping_proof()
    if signs.status != PROVED or damping != PROVED:
        return NOT_PROVED, f"the identity holds; xi E' > 0: {signs.status}; (21): {why}", None
    return (
        PROVED,
        "V1_dot + rho - w v = -sum xi E'(xi) (S + k_dot/k) identically, <= 0 by Lemma 1's "
        "premise xi E' > 0 (proved) and (21)",
        None,
    )


@functools.lru_cache(maxsize=16)
def _closing(design: Design, law: AdaptationLaw) -> _Decided:
    status, detail, found = _per_sides(design, _closing_residual(law))
    what = "V2_dot + rho + v^T Kv v - (the sum (22) leaves), by (27), (22), (29) and the law"
    return status, f"{what}: {detail}", found
