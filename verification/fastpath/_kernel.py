"""The fast path: a compiled closed-loop right-hand side and an adaptive Dormand-Prince 5(4).

This is a second, independent implementation of the plant and controller of ``controller/``,
written in scalar form for numba. ``tests/verification`` checks it against ``controller`` state
by state and trajectory by trajectory. A scenario reaches it packed into flat arrays by
:func:`pack`.

The controller design (:mod:`controller.designs`) is data: an integer code for its shape, the
form of its limits, whether it has a barrier and its constant limits, packed into ``params``;
:func:`_limits`, :func:`_energy` and :func:`_coupling` branch on them, and the plant and the
integrator never see them. A design is not passed as a jitted function, which numba's on-disk
cache would compile again in every process (docs/explanation/performance.md). A design from an
installed package (code :data:`PLUGIN`) reaches the kernel through :func:`_plugin_shape` and
:func:`_plugin_slope`, which return ``nan`` here: :mod:`verification.fastpath._generated`
writes this module's text out again with the two bound to the design's own functions, once per
design, so that its fast path is compiled, and cached on disk, as a module of its own.

The pair is the 5(4) one everywhere: the properties are judged at the accepted steps, which
the 8(5,3) pair would space too widely on a ringing loop (docs/explanation/accuracy.md). A
feasible-set map asks only whether ``x`` stays inside; on a smooth field it runs the 8(5,3)
pair with the region judged at points inside its steps too
(:func:`verification.fastpath._dop853.keeps_region`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TYPE_CHECKING, Any, TypeVar

import numba
import numpy as np
from numba.core import types
from numba.extending import intrinsic
from numpy.typing import NDArray

from controller import (
    BreathingBox,
    Circle,
    EllipseConstraint,
    Lissajous,
    Scenario,
    ScenarioError,
    StaticBox,
    law_named,
)
from controller.designs import (
    DESIGNS,
    ConstantBarrier,
    Design,
    Quadratic,
    TimeVaryingAsymmetricBarrier,
    design_of,
)
from verification.catalog import (
    ADAPTATION_FROZEN,
    ALPHA_DOT_DROPPED,
    ALPHA_DOT_TERM,
    BARRIER_SIDE,
    COUPLING_CAP,
    COUPLING_CAPPED,
    COUPLING_DROPPED,
    COUPLING_SATURATED,
    COUPLING_SHAPE,
    COUPLING_SIGN,
    CUBIC_SIGN,
    DAMPING_DROPPED,
    DAMPING_LAMBDA_ONLY,
    DAMPING_ONE_SIDED,
    DAMPING_RATE_SIGN,
    FEEDFORWARD_DROPPED,
    GAMMA_SLOT,
    HALF_HORIZON,
    KV_SIGN,
    KZ_AXIS,
    LIMIT_RATE,
    LIMITS_NAN,
    NEAR_BARRIER_SLOW,
    NEAR_SLOW_GAP,
    PLANT_CORIOLIS,
    REFERENCE_ACCELERATION,
    REFERENCE_PHASE,
    REGRESSOR_CORIOLIS,
    REGRESSOR_SWAP,
    SINGULAR_PLANT,
)
from verification.fastpath import _numba_cache
from verification.fastpath._mutants import DEFECT_CODES

_numba_cache.install()  # before the first dispatch: cache loads skip the compiler's registries

_T = TypeVar("_T")
Array = NDArray[np.float64]

COMPLETED, BARRIER_REACHED, DIVERGED, BUDGET_EXHAUSTED, STEP_UNDERFLOW = 0, 1, 2, 3, 4
#: The status of :func:`integrate` with ``region`` when a step leaves ``|x_i| < kc_i``.
LEFT_REGION = 5
#: The status of a run that came closer to the barrier than its coordinates resolve
#: (:data:`_UNRESOLVED`): it stops at its last accepted state, never on a floored value.
RESOLUTION_REACHED = 6
#: :func:`evaluate`'s statuses. ``_UNRESOLVED``: the state is inside the barrier's domain, but
#: closer to it than the field can be evaluated there (a plug-in's shape takes ``1 - |xi|`` as a
#: double, which has lost its relative precision below the smallest normal double).
OK, _OUTSIDE, _NONFINITE, _UNRESOLVED = 0, 1, 2, 3
_BOX, _ELLIPSE = 0, 1

#: The kernel's code of each design of ``controller.designs.DESIGNS``: its shape ``E``.
DESIGN_CODES = {"tv-asymmetric-blf": 0, "constant-barrier": 1, "quadratic": 2}
_TIME_VARYING, _CONSTANT_BARRIER, _QUADRATIC = 0, 1, 2
#: The code of a design from an installed package: its shape is :func:`_plugin_shape`.
PLUGIN = 3
#: The forms of the limits (``LIMITS_SLOT``): (12)-(13) of the paper, or constant per axis.
LIMITS_TIME_VARYING, LIMITS_CONSTANT = 0, 1
#: The slots of ``params`` (:func:`pack`), by name: the plant (masses, link lengths, base
#: position), the gains (lambda, Gamma, Kv, Kz per axis), the law's sign and mutation code, the
#: design's code and its constant limits per axis, the elbow branch (for the inverse
#: kinematics of the gap coordinates), the form of the design's limits and whether it has a
#: barrier (1) or not (0), and the torque limit per axis (``inf``: none).
M1, M2, L1, L2, BASE_X, BASE_Y = 0, 1, 2, 3, 4, 5
LAMBDA, GAMMA_1, GAMMA_2, KV_1, KV_2, KZ_1, KZ_2 = 6, 7, 8, 9, 10, 11, 12
LAW_SIGN, MUTATION_SLOT, DESIGN_SLOT, CONSTANT_1, CONSTANT_2, ELBOW_SLOT = 13, 14, 15, 16, 17, 18
LIMITS_SLOT, BARRIER_SLOT, TORQUE_1, TORQUE_2 = 19, 20, 21, 22
PARAM_SLOTS = 23
#: The coordinates of the position part of a state: the joint angles ``q`` (the fast path and
#: the plant's own), or the gap coordinates ``u`` (:func:`evaluate`), which carry the distance
#: to the barrier with full relative precision. ``PHYSICAL``: the gap coordinates against ``t``
#: itself, unscaled (``sigma = 1``): the field's physical size at a state closer to the barrier
#: than ``q`` resolves (:func:`approach_profile`), infinite where it passes the double range.
JOINT, GAP, PHYSICAL = 0, 1, 2


def pack(scenario: Scenario) -> tuple[Array, Array, int, Array]:
    """Flatten a scenario into ``(plant and gains, reference, constraint kind, constraint)``.

    Both reference families become per-axis sinusoids ``xd_i = c_i + A_i sin(w_i t + phi_i)``;
    the static box is a breathing box of zero amplitude. The design is its code
    (:data:`DESIGN_CODES`, or :data:`PLUGIN`), the form of its limits, whether it has a barrier
    and its constant limits per axis (:func:`form_of`).

    Raises
    ------
    TypeError
        For a reference or constraint the fast path does not know.
    ScenarioError
        For a design whose equations the fast path cannot follow (:func:`form_of`).
    """
    r, g = scenario.robot, scenario.gains
    law = law_named(scenario.law)
    design = design_of(scenario)
    code, limits = form_of(design)
    params = np.full(PARAM_SLOTS, np.nan)
    params[[M1, M2, L1, L2, BASE_X, BASE_Y]] = (r.m1, r.m2, r.l1, r.l2, *r.base)
    params[[LAMBDA, GAMMA_1, GAMMA_2, KV_1, KV_2, KZ_1, KZ_2]] = (g.lam, *g.Gamma, *g.Kv, *g.Kz)
    params[[LAW_SIGN, MUTATION_SLOT]] = (law.sign, law.mutation or DEFECT_CODES.get(law.name, 0))
    params[[DESIGN_SLOT, CONSTANT_1, CONSTANT_2]] = (code, *design.constants(scenario))
    params[[LIMITS_SLOT, BARRIER_SLOT]] = (limits, float(design.has_barrier))
    params[ELBOW_SLOT] = float(scenario.elbow)
    params[[TORQUE_1, TORQUE_2]] = scenario.torque_limit or (math.inf, math.inf)
    ref, con = scenario.reference, scenario.constraint
    pack_reference = REFERENCE_PACKERS.get(type(ref))
    if pack_reference is None:
        raise TypeError(f"the fast path has no kernel for reference {type(ref).__name__}")
    pack_constraint = CONSTRAINT_PACKERS.get(type(con))
    if pack_constraint is None:
        raise TypeError(f"the fast path has no kernel for constraint {type(con).__name__}")
    kind, constraint = pack_constraint(con)
    return params, pack_reference(ref), kind, constraint


#: The methods of :class:`~controller.designs.Design` the fast path follows in its own
#: compiled form: a design that defines any of them anew has no fast path.
FIXED_METHODS = (
    "barrier_variable",
    "active_limit",
    "inside",
    "energy",
    "slope",
    "coupling",
    "damping",
    "dissipation",
)


def is_built_in(design: Design) -> bool:
    """Whether the kernel has a code of its own for the design (:data:`DESIGN_CODES`)."""
    return design.name in DESIGN_CODES and DESIGNS.get(design.name) is design


def form_of(design: Design) -> tuple[int, int]:
    """``(code, limits)``: the kernel's code of a design's shape and the form of its limits.

    A built-in design has its code (:data:`DESIGN_CODES`). A design from an installed package
    is :data:`PLUGIN`; the fast path compiles its own ``shape``, ``shape_slope``, ``shape_at``
    and ``shape_slope_at`` (:mod:`verification.fastpath._generated`), and takes its limits in one of
    the two forms it knows: those of (12)-(13) (``limits`` inherited from
    :class:`~controller.designs.TimeVaryingAsymmetricBarrier`) or constant per axis
    (inherited from :class:`~controller.designs.ConstantBarrier` or
    :class:`~controller.designs.Quadratic`, valued by the design's ``constants``).

    Raises
    ------
    ScenarioError
        Naming the method the fast path cannot follow.
    """
    name = design.name
    if is_built_in(design):
        code = DESIGN_CODES[name]
        return code, LIMITS_TIME_VARYING if code == _TIME_VARYING else LIMITS_CONSTANT
    where = f"design {name!r} has no compiled fast path"
    cls = type(design)
    for method in FIXED_METHODS:
        if getattr(cls, method) is not getattr(Design, method):
            raise ScenarioError(
                "controller design",
                f"{where}: it defines {method} anew, which the fast path computes as "
                f"controller.designs.Design does",
            )
    if cls.limits is TimeVaryingAsymmetricBarrier.limits:
        return PLUGIN, LIMITS_TIME_VARYING
    if cls.limits in (ConstantBarrier.limits, Quadratic.limits):
        return PLUGIN, LIMITS_CONSTANT
    raise ScenarioError(
        "controller design",
        f"{where}: its limits are its own; the fast path knows those of (12)-(13) "
        f"(TimeVaryingAsymmetricBarrier's) and constant ones (ConstantBarrier's or "
        f"Quadratic's, valued by constants())",
    )


def _circle(ref: Circle) -> Array:
    # A circle is the sinusoids xd_i = c_i + R sin(w t + phi_i), phi_1 = phase + pi/2.
    phase = ref.phase + math.pi / 2
    return np.array([*ref.center, ref.radius, ref.radius, ref.rate, ref.rate, phase, ref.phase])


def _lissajous(ref: Lissajous) -> Array:
    return np.array([*ref.center, *ref.amplitude, *ref.rate, *ref.phase])


def _static_box(con: StaticBox) -> tuple[int, Array]:
    # A breathing box of zero amplitude.
    return _BOX, np.array([*con.half_width, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])


def _breathing_box(con: BreathingBox) -> tuple[int, Array]:
    return _BOX, np.array([*con.mean, *con.amplitude, *con.rate, *con.phase])


def _ellipse(con: EllipseConstraint) -> tuple[int, Array]:
    return _ELLIPSE, np.array(con.semi_axes, dtype=float)


#: How each reference shape the fast path knows is packed: per-axis sinusoids
#: ``(c_1, c_2, A_1, A_2, w_1, w_2, phi_1, phi_2)``. A shape is one entry here.
REFERENCE_PACKERS: dict[type, Callable[[Any], Array]] = {Circle: _circle, Lissajous: _lissajous}
#: How each constraint shape is packed: the compiled shape's kind and its numbers.
CONSTRAINT_PACKERS: dict[type, Callable[[Any], tuple[int, Array]]] = {
    StaticBox: _static_box,
    BreathingBox: _breathing_box,
    EllipseConstraint: _ellipse,
}


@numba.njit(cache=True, inline="always")
def _sinusoid(t: float, c: float, a: float, w: float, phi: float) -> tuple[float, float, float]:
    s, co = math.sin(w * t + phi), math.cos(w * t + phi)
    return c + a * s, a * w * co, -a * w * w * s


@numba.njit(cache=True, inline="always")
def _ellipse_limit(
    a: float, b: float, y: float, yd: float, ydd: float
) -> tuple[float, float, float]:
    """``kc = a sqrt(1 - y^2/b^2)`` of eq. (41) and its derivatives along ``y(t)``."""
    s = 1.0 - y * y / (b * b)
    if not s > 0.0:
        return 0.0, 0.0, 0.0
    sd = -2.0 * y * yd / (b * b)
    sdd = -2.0 * (yd * yd + y * ydd) / (b * b)
    root = math.sqrt(s)
    return a * root, a * sd / (2.0 * root), a * (sdd / (2.0 * root) - sd * sd / (4.0 * s * root))


#: Columns of the signal rows written by :func:`signals_along`.
SIGNALS = (
    *("x1", "x2", "xdot1", "xdot2", "xd1", "xd2", "z1", "z2", "xi1", "xi2", "ka1", "ka2"),
    *("kb1", "kb2", "kc1", "kc2", "alpha1", "alpha2", "v1", "v2", "tau1", "tau2", "g1", "g2"),
    # 1 - |xi_i| and kc_i - |x_i|: the barrier's and the constraint's margins, exact to the
    # last bit in the gap coordinates (where xi itself may round to +-1; a distance below the
    # smallest double reads as that, 5e-324), as computed in the joint coordinates otherwise.
    *("gap1", "gap2", "room1", "room2"),
    # The absolute evaluation of each component of the field: every term of every sum on the
    # way from the state (alpha, v, the regressor psi, the forces f = -Kv v + psi theta_hat +
    # g, tau = J^T f, M qddot = tau - C qdot, theta_hat_dot = -Gamma psi^T v) taken by its
    # size, divisions by J's and M's determinants with their condition: what the rounding of
    # the operations scales with, however much the sums cancel (field_rounding).
    *("size1", "size2", "size3", "size4", "size5", "size6"),
    *("V1", "V2"),
    # dV2/dqdot = M J^-1 v (the kinetic part, v = J qdot - alpha(t, x)) and dV2/dtheta_hat =
    # Gamma^-1 theta_tilde: exact, for v2_step_tolerance.
    *("dV2_dqdot1", "dV2_dqdot2", "dV2_dtheta_hat1", "dV2_dtheta_hat2"),
)
_N_SIGNALS = len(SIGNALS)
_V2 = SIGNALS.index("V2")
_SIZES = SIGNALS.index("size1")


@numba.njit(cache=True, inline="always")
def _limits(
    form: int, kc: float, kcd: float, kcdd: float, r: float, rd: float, rdd: float, k: float
) -> tuple[float, float, float, float, float, float]:
    """``(ka, kb, ka_dot, kb_dot, ka_ddot, kb_ddot)``: (12)-(13), or the constant ``k``."""
    if form == LIMITS_TIME_VARYING:
        return kc + r, kc - r, kcd + rd, kcd - rd, kcdd + rdd, kcdd - rdd
    return k, k, 0.0, 0.0, 0.0, 0.0


@numba.njit(cache=True)
def _frame(
    t: float, params: Array, reference: Array, kind: int, constraint: Array
) -> tuple[
    tuple[float, float, float, float, float, float, float, float, float, float],
    tuple[float, float, float, float, float, float, float, float, float, float],
]:
    """Per axis at time ``t``, the reference and the design's limits.

    Each axis' is ``(xd, xd_dot, xd_ddot, kc, ka, kb, ka_dot, kb_dot, ka_ddot, kb_ddot)``.
    """
    form = int(params[LIMITS_SLOT])
    mutation = int(params[MUTATION_SLOT])
    phase1, phase2 = reference[6], reference[7]
    if mutation == REFERENCE_PHASE:
        phase1, phase2 = -phase1, -phase2
    r1, rd1, rdd1 = _sinusoid(t, reference[0], reference[2], reference[4], phase1)
    r2, rd2, rdd2 = _sinusoid(t, reference[1], reference[3], reference[5], phase2)
    if kind == _BOX:
        kc1, kcd1, kcdd1 = _sinusoid(t, constraint[0], constraint[2], constraint[4], constraint[6])
        kc2, kcd2, kcdd2 = _sinusoid(t, constraint[1], constraint[3], constraint[5], constraint[7])
    else:
        kc1, kcd1, kcdd1 = _ellipse_limit(constraint[0], constraint[1], r2, rd2, rdd2)
        kc2, kcd2, kcdd2 = _ellipse_limit(constraint[1], constraint[0], r1, rd1, rdd1)
    if mutation == LIMIT_RATE:
        kcd1, kcd2 = -kcd1, -kcd2
    elif mutation == LIMITS_NAN:
        kc1 = math.nan
    ka1, kb1, kad1, kbd1, kadd1, kbdd1 = _limits(
        form, kc1, kcd1, kcdd1, r1, rd1, rdd1, params[CONSTANT_1]
    )
    ka2, kb2, kad2, kbd2, kadd2, kbdd2 = _limits(
        form, kc2, kcd2, kcdd2, r2, rd2, rdd2, params[CONSTANT_2]
    )
    return (
        (r1, rd1, rdd1, kc1, ka1, kb1, kad1, kbd1, kadd1, kbdd1),
        (r2, rd2, rdd2, kc2, ka2, kb2, kad2, kbd2, kadd2, kbdd2),
    )


#: The smallest positive normal double: a gap ``1 - |xi|`` below it has lost relative precision.
SMALLEST_NORMAL = 2.2250738585072014e-308


@numba.njit(cache=True, inline="always")
def _log1pexp(a: float) -> float:
    """``log(1 + e^a)`` without overflow."""
    return a + math.log1p(math.exp(-a)) if a > 0.0 else math.log1p(math.exp(a))


@numba.njit(cache=True, inline="always")
def _log_rooms(u: float, half: float) -> tuple[float, float]:
    """``(log(k_a + z), log(k_b - z))`` for ``z = c + half tanh(u)``.

    Both are formed without cancellation or underflow: ``k_b - z = half (1 - tanh u) = 2 half /
    (1 + e^(2u))`` and ``k_a + z = half (1 + tanh u) = 2 half / (1 + e^(-2u))``, so every bit of
    the distance is kept however small it is (its logarithm, where the distance itself would
    underflow).
    """
    log_twice = math.log(2.0 * half)
    return log_twice - _log1pexp(-2.0 * u), log_twice - _log1pexp(2.0 * u)


@numba.njit(cache=True, inline="always")
def _plugin_shape(xi: float, gap: float) -> float:
    """A plug-in design's ``E(xi)``, ``gap = 1 - |xi|`` (exact in the gap coordinates).

    It is ``nan`` here, the design's own ``shape_at`` in its generated module.
    """
    return math.nan


@numba.njit(cache=True, inline="always")
def _plugin_slope(xi: float, gap: float) -> float:
    """A plug-in design's ``E'(xi)``, ``gap = 1 - |xi|``.

    It is ``nan`` here, the design's own ``shape_slope_at`` in its generated module.
    """
    return math.nan


@numba.njit(cache=True, inline="always")
def _energy(
    design: int,
    xi1: float,
    xi2: float,
    log_om1: float,
    log_om2: float,
    gap1: float,
    gap2: float,
    gap: bool,
) -> float:
    """``V1 = E(xi_1) + E(xi_2)``.

    ``log_om_i = log(1 - xi_i^2)`` where the gap coordinates carry it, ``gap_i = 1 - |xi_i|``.
    """
    if design == _QUADRATIC:
        return 0.5 * (xi1 * xi1 + xi2 * xi2)
    if design == PLUGIN:
        return _plugin_shape(xi1, gap1) + _plugin_shape(xi2, gap2)
    if gap:
        return -0.5 * (log_om1 + log_om2)
    return -0.5 * (math.log1p(-xi1 * xi1) + math.log1p(-xi2 * xi2))


@numba.njit(cache=True, inline="always")
def _coupling(design: int, xi: float, k: float, om: float) -> float:
    """``g = -E'(xi) / k`` on the active limit ``k``, ``om = 1 - xi^2``.

    This is (31) for a log barrier.
    """
    if design == _QUADRATIC:
        return -xi / k
    if design == PLUGIN:
        return -_plugin_slope(xi, 1.0 - abs(xi)) / k
    return -xi / (k * om)


@numba.njit(cache=True, inline="always")
def _axis(
    z: float,
    zd: float,
    rd: float,
    rdd: float,
    ka: float,
    kb: float,
    kad: float,
    kbd: float,
    kadd: float,
    kbdd: float,
    lam: float,
    kz: float,
    mutation: int,
    design: int,
    barrier: bool,
    log_gap: float,
    log_sigma: float,
    gap_coordinates: bool,
    sampled: bool,
) -> tuple[int, float, float, float, float, float, float, float, float]:
    """One axis of eqs. (16)-(20), (26), (31).

    It returns ``(status, xi, gap, log_om, alpha, alpha_dot, g, alpha_size, alpha_dot_size)``,
    ``gap = 1 - |xi|``, ``log_om = log(1 - xi^2)``, and the sizes of the terms ``alpha`` and
    ``alpha_dot`` sum; ``status`` is :func:`evaluate`'s.

    In the gap coordinates ``log_gap`` gives ``log(1 - |xi|)`` exactly, and ``g`` is returned
    times ``sigma = e^log_sigma`` (the rescaling of :func:`rescaled`): ``sigma / (1 - xi^2)``
    is formed from logarithms, and stays finite and exact however close the barrier is. In the
    joint coordinates both are ignored. ``gap`` itself underflows to 0 below ``e^-745``; the
    built-in forms never use it there, but a plug-in's shape takes it as a double, so a gap
    below :data:`SMALLEST_NORMAL` is ``_UNRESOLVED`` for a plug-in: no value is floored. Only
    a ``sampled`` evaluation (:func:`approach_profile`, which asks how large the field gets on
    the way to the barrier, not where a run goes) takes the shape at such a gap, down to the
    barrier itself (``gap = 0``).
    """
    if (z > 0.0) != (mutation == BARRIER_SIDE):
        k, kd = kb, kbd
    else:
        k, kd = ka, kad
    xi = z / kb if z > 0.0 else z / ka
    status = OK
    if gap_coordinates:
        gap = math.exp(log_gap)
        log_om = log_gap + math.log(2.0 - gap)
        if design == PLUGIN and not (sampled or gap >= SMALLEST_NORMAL):
            status = _UNRESOLVED
    else:
        gap = 1.0 - abs(xi)
        log_om = 0.0
        if barrier and not abs(xi) < 1.0:
            status = _OUTSIDE
    if not (ka > 0.0 and kb > 0.0):
        status = _OUTSIDE
    if status != OK:
        return status, xi, gap, log_om, 0.0, 0.0, 0.0, 0.0, 0.0
    ra, rb = kad / ka, kbd / kb
    s = math.sqrt(ra * ra + rb * rb + lam)
    sd = (ra * (kadd / ka - ra * ra) + rb * (kbdd / kb - rb * rb)) / s
    if mutation == DAMPING_DROPPED or (mutation == DAMPING_ONE_SIDED and z <= 0.0):
        s, sd = 0.0, 0.0
    elif mutation == DAMPING_RATE_SIGN:
        sd = -sd
    elif mutation == DAMPING_LAMBDA_ONLY:
        s, sd = math.sqrt(lam), 0.0
    cubic = -kz if mutation != CUBIC_SIGN else kz
    ff, ffd = (rd, rdd) if mutation != FEEDFORWARD_DROPPED else (0.0, 0.0)
    if mutation == REFERENCE_ACCELERATION:
        ffd = 0.0
    alpha = cubic * z**3 / (k * k) + ff - z * s
    alpha_dot = 3.0 * cubic * z * z * zd / (k * k) - 2.0 * cubic * z**3 * kd / k**3 + ffd - zd * s
    if mutation != ALPHA_DOT_TERM:
        alpha_dot -= z * sd
    # The size of the terms each sums (for the field's rounding bound, field_rounding).
    alpha_size = abs(cubic * z**3 / (k * k)) + abs(ff) + abs(z * s)
    alpha_dot_size = abs(3.0 * cubic * z * z * zd / (k * k)) + abs(2.0 * cubic * z**3 * kd / k**3)
    alpha_dot_size += abs(ffd) + abs(zd * s) + abs(z * sd)
    ratio = z / k  # xi on the active side
    if gap_coordinates and design == PLUGIN:
        # sigma E'(xi) / k from logarithms: E' may be past the double range where sigma is not.
        slope = _plugin_slope(ratio, gap)
        g = 0.0
        if slope != 0.0:
            size = math.exp(log_sigma + math.log(abs(slope)) - math.log(k))
            g = -math.copysign(size, slope)
    elif gap_coordinates and mutation != BARRIER_SIDE:
        shape = log_gap if mutation == COUPLING_SHAPE else log_om
        g = -ratio / k * math.exp(log_sigma - shape)
    else:
        om = 1.0 - abs(ratio) if mutation == COUPLING_SHAPE else 1.0 - ratio * ratio
        g = _coupling(design, ratio, k, om)
        if gap_coordinates:
            g *= math.exp(log_sigma)
    if mutation == COUPLING_SIGN:
        g = -g
    elif mutation == COUPLING_DROPPED:
        g = 0.0
    elif mutation == COUPLING_CAPPED:
        cap = COUPLING_CAP * (math.exp(log_sigma) if gap_coordinates else 1.0)
        g = max(-cap, min(cap, g))
    elif mutation == COUPLING_SATURATED:
        # cap tanh(g / cap), on the rescaled g as on the plain one: sigma cap tanh(g / (sigma
        # cap)); where sigma cap underflows, so does the saturated force it bounds.
        cap = COUPLING_CAP * (math.exp(log_sigma) if gap_coordinates else 1.0)
        g = cap * math.tanh(g / cap) if cap > 0.0 else 0.0
    return OK, xi, gap, log_om, alpha, alpha_dot, g, alpha_size, alpha_dot_size


@numba.njit(cache=True, inline="always")
def _unscaled(value: float, sigma: float) -> float:
    """``value / sigma``: a rescaled quantity at the state itself (``+-inf`` for ``sigma = 0``)."""
    if sigma > 0.0:
        return value / sigma
    return math.copysign(math.inf, value) if value != 0.0 else 0.0


@numba.njit(cache=True, inline="always")
def _inverse_kinematics(
    x1: float, x2: float, l1: float, l2: float, bx: float, by: float, elbow: float
) -> tuple[float, float]:
    """Joint angles on the branch ``sign(q2) = elbow`` with ``Omega(q) = x``.

    As ``Robot.inverse_kinematics``; ``nan`` out of reach.
    """
    r1, r2 = x1 - bx, x2 - by
    c2 = (r1 * r1 + r2 * r2 - l1 * l1 - l2 * l2) / (2.0 * l1 * l2)
    if not abs(c2) <= 1.0:
        return math.nan, math.nan
    q2 = elbow * math.acos(c2)
    return math.atan2(r2, r1) - math.atan2(l2 * math.sin(q2), l1 + l2 * math.cos(q2)), q2


if TYPE_CHECKING:

    def _at_run_time(value: _T) -> _T:
        """``value`` typed as a run-time value of its type, not as a literal (below)."""
        return value

else:

    @intrinsic
    def _at_run_time(typingctx: Any, value: Any) -> Any:
        """``value`` typed as a run-time value of its type, not as a literal.

        A call of a compiled function with a constant argument (``True``, :data:`JOINT`)
        types it as a literal, and numba compiles the callee once per combination of literals
        it is called with: :func:`evaluate` three times (docs/explanation/performance.md).
        Its callers pass its two flags through this, so that it is compiled once; its
        branches on them are taken at run time.
        """
        unliteral = types.unliteral(value)

        def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
            return context.cast(builder, args[0], signature.args[0], unliteral)

        return unliteral(value), codegen


@numba.njit(cache=True)
def evaluate(
    t: float,
    y: Array,
    params: Array,
    reference: Array,
    kind: int,
    constraint: Array,
    dy: Array,
    signals: Array,
    want_signals: bool,
    coordinates: int,
) -> int:
    """Closed-loop derivative of the state into ``dy``; returns a status.

    In the joint coordinates (:data:`JOINT`) the state is ``y = [q, qdot, theta_hat]`` and
    ``dy`` its derivative. In the gap coordinates (:data:`GAP`) it is ``[u, qdot, theta_hat]``
    with, per axis, ``z_i = c_i + h_i tanh(u_i)``, ``c = (k_b - k_a) / 2``, ``h = (k_a + k_b) /
    2``: ``u`` runs over the real line while ``z`` runs over the barrier's interval ``-k_a < z <
    k_b`` (for the paper's limits ``u = atanh(x / kc)``), and the distance to either barrier,
    ``k_b - z = h (1 - tanh u)``, keeps its relative precision however small it gets, where
    ``q`` and ``x`` cannot resolve it below about ``1e-16`` m. The joint angles are ``q =
    Omega^-1(xd + z)`` on the scenario's elbow branch, and ``dy = [u_dot, qddot,
    theta_hat_dot]`` with ``u_dot = (z_dot - c_dot - h_dot tanh u) h / ((k_a + z)(k_b - z))``.
    ``xi``, ``1 - xi^2``, ``V1`` and the coupling ``g`` are computed from the exact distance;
    everything else, smooth in ``x``, from the rounded ``x``.

    In :data:`PHYSICAL` the state is that of :data:`GAP` and ``dy`` its derivative against
    ``t`` itself, unscaled.

    ``_OUTSIDE`` when some ``|xi_i| >= 1`` (the controller is undefined there), ``_UNRESOLVED``
    when the state is closer to the barrier than the field can be evaluated (:func:`_axis`),
    ``_NONFINITE`` when a derivative is not finite, else ``OK``. With ``want_signals``, the row of
    :data:`SIGNALS` at this state is written into ``signals``.
    """
    m1, m2, l1, l2 = params[M1], params[M2], params[L1], params[L2]
    bx, by, lam = params[BASE_X], params[BASE_Y], params[LAMBDA]
    mutation = int(params[MUTATION_SLOT])
    design = int(params[DESIGN_SLOT])
    barrier = params[BARRIER_SLOT] != 0.0
    gap_coordinates = coordinates != JOINT
    w1, w2, th1, th2 = y[2], y[3], y[4], y[5]
    (
        (r1, rd1, rdd1, kc1, ka1, kb1, kad1, kbd1, kadd1, kbdd1),
        (r2, rd2, rdd2, kc2, ka2, kb2, kad2, kbd2, kadd2, kbdd2),
    ) = _frame(t, params, reference, kind, constraint)

    log_gap1, log_gap2, log_sigma, sigma = 0.0, 0.0, 0.0, 1.0
    lb1, la1, lb2, la2 = 0.0, 0.0, 0.0, 0.0
    if gap_coordinates:
        half1, half2 = 0.5 * (ka1 + kb1), 0.5 * (ka2 + kb2)
        tanh1, tanh2 = math.tanh(y[0]), math.tanh(y[1])
        z1 = 0.5 * (kb1 - ka1) + half1 * tanh1
        z2 = 0.5 * (kb2 - ka2) + half2 * tanh2
        lb1, la1 = _log_rooms(y[0], half1)
        lb2, la2 = _log_rooms(y[1], half2)
        log_gap1 = la1 - math.log(kb1) if z1 > 0.0 else lb1 - math.log(ka1)
        log_gap2 = la2 - math.log(kb2) if z2 > 0.0 else lb2 - math.log(ka2)
        # sigma = sech^2(u1) sech^2(u2), and sech^2(u) = (k_a + z)(k_b - z) / h^2.
        log_sigma = lb1 + la1 - 2.0 * math.log(half1) + lb2 + la2 - 2.0 * math.log(half2)
        if coordinates == PHYSICAL:
            log_sigma = 0.0
        sigma = math.exp(log_sigma)
        x1, x2 = r1 + z1, r2 + z2
        q1, q2 = _inverse_kinematics(x1, x2, l1, l2, bx, by, params[ELBOW_SLOT])
        if not (math.isfinite(q1) and math.isfinite(q2)):
            return _OUTSIDE
    else:
        q1, q2 = y[0], y[1]
    s1, c1 = math.sin(q1), math.cos(q1)
    s2, c2 = math.sin(q2), math.cos(q2)
    s12, c12 = math.sin(q1 + q2), math.cos(q1 + q2)
    w12 = w1 + w2
    if not gap_coordinates:
        x1 = bx + l1 * c1 + l2 * c12
        x2 = by + l1 * s1 + l2 * s12
        z1, z2 = x1 - r1, x2 - r2
    j11, j12 = -l1 * s1 - l2 * s12, -l2 * s12
    j21, j22 = l1 * c1 + l2 * c12, l2 * c12
    jd11, jd12 = -l1 * c1 * w1 - l2 * c12 * w12, -l2 * c12 * w12
    jd21, jd22 = -l1 * s1 * w1 - l2 * s12 * w12, -l2 * s12 * w12
    det = j11 * j22 - j12 * j21
    xdot1 = j11 * w1 + j12 * w2
    xdot2 = j21 * w1 + j22 * w2
    zd1, zd2 = xdot1 - rd1, xdot2 - rd2

    # In the gap coordinates g comes times sigma, and so does everything below: the field
    # against the rescaled time (sigma = 1 in the joint coordinates, a multiplication that
    # changes no bit).
    # fmt: off
    status1, xi1, gap1, log_om1, a1, ad1, g1, as1, ads1 = _axis(
        z1, zd1, rd1, rdd1, ka1, kb1, kad1, kbd1, kadd1, kbdd1, lam, params[KZ_1], mutation,
        design, barrier, log_gap1, log_sigma, gap_coordinates, coordinates == PHYSICAL,
    )
    status2, xi2, gap2, log_om2, a2, ad2, g2, as2, ads2 = _axis(
        z2, zd2, rd2, rdd2, ka2, kb2, kad2, kbd2, kadd2, kbdd2, lam,
        params[KZ_1] if mutation == KZ_AXIS else params[KZ_2], mutation,
        design, barrier, log_gap2, log_sigma, gap_coordinates, coordinates == PHYSICAL,
    )
    # fmt: on
    if status1 == _OUTSIDE or status2 == _OUTSIDE:
        return _OUTSIDE
    if status1 != OK or status2 != OK:
        return _UNRESOLVED
    v1, v2 = xdot1 - a1, xdot2 - a2
    if mutation == ALPHA_DOT_DROPPED:
        ad1, ad2 = 0.0, 0.0

    # Regressor psi(alpha_dot, alpha, x, xdot) = J^-T [A u, B u + B_C w], see Robot.regressor.
    wa1 = (j22 * a1 - j12 * a2) / det
    wa2 = (j11 * a2 - j21 * a1) / det
    e1 = ad1 - (jd11 * wa1 + jd12 * wa2)
    e2 = ad2 - (jd21 * wa1 + jd22 * wa2)
    u1 = (j22 * e1 - j12 * e2) / det
    u2 = (j11 * e2 - j21 * e1) / det
    b11 = l1 * l1 + l2 * l2 + 2.0 * l1 * l2 * c2
    b12 = l2 * l2 + l1 * l2 * c2
    b22 = l2 * l2
    h = l1 * l2 * s2
    p1 = l1 * l1 * u1  # A u = (l1^2 u1, 0)
    coriolis = 0.0 if mutation == REGRESSOR_CORIOLIS else h
    n1 = b11 * u1 + b12 * u2 + coriolis * (-w2 * wa1 - w12 * wa2)
    n2 = b12 * u1 + b22 * u2 + coriolis * w1 * wa1
    psi11, psi21 = j22 * p1 / det, -j12 * p1 / det
    psi12, psi22 = (j22 * n1 - j21 * n2) / det, (j11 * n2 - j12 * n1) / det
    if mutation == REGRESSOR_SWAP:
        psi11, psi21, psi12, psi22 = psi12, psi22, psi11, psi21

    kv1, kv2 = params[KV_1], params[KV_2]
    if mutation == KV_SIGN:
        kv1, kv2 = -kv1, -kv2
    f1 = (-kv1 * v1 + psi11 * th1 + psi12 * th2) * sigma + g1
    f2 = (-kv2 * v2 + psi21 * th1 + psi22 * th2) * sigma + g2
    tau1 = j11 * f1 + j21 * f2
    tau2 = j12 * f1 + j22 * f2
    # The torque the plant receives: the law's cut to the limit (against the rescaled time,
    # the limit times sigma). A nan passes through, as the comparisons are false for it.
    in1, in2 = tau1, tau2
    cap1, cap2 = params[TORQUE_1] * sigma, params[TORQUE_2] * sigma
    if in1 > cap1:
        in1 = cap1
    elif in1 < -cap1:
        in1 = -cap1
    if in2 > cap2:
        in2 = cap2
    elif in2 < -cap2:
        in2 = -cap2

    # Plant (39): M qddot = tau - C qdot with the true masses.
    m11 = m1 * l1 * l1 + m2 * b11
    m12 = m2 * b12
    m22 = m2 * b22
    rhs1 = in1 - m2 * h * (-w2 * w1 - w12 * w2) * sigma
    rhs2 = in2 - m2 * h * w1 * w1 * sigma
    if mutation == PLANT_CORIOLIS:
        rhs1 = in1 + m2 * h * (-w2 * w1 - w12 * w2) * sigma
        rhs2 = in2 + m2 * h * w1 * w1 * sigma
    mdet = m11 * m22 - m12 * m12 if mutation != SINGULAR_PLANT else 0.0
    if gap_coordinates:
        # sigma u_dot = (z_dot - c_dot - h_dot tanh u) h sigma / ((k_a + z)(k_b - z)).
        dy[0] = (
            (zd1 - 0.5 * (kbd1 - kad1) - 0.5 * (kad1 + kbd1) * tanh1)
            * half1
            * math.exp(log_sigma - lb1 - la1)
        )
        dy[1] = (
            (zd2 - 0.5 * (kbd2 - kad2) - 0.5 * (kad2 + kbd2) * tanh2)
            * half2
            * math.exp(log_sigma - lb2 - la2)
        )
    else:
        dy[0] = w1
        dy[1] = w2
    dy[2] = (m22 * rhs1 - m12 * rhs2) / mdet
    dy[3] = (m11 * rhs2 - m12 * rhs1) / mdet
    sign = params[LAW_SIGN] if mutation != ADAPTATION_FROZEN else 0.0
    dy[4] = sign * params[GAMMA_1] * (psi11 * v1 + psi21 * v2) * sigma
    gamma2 = params[GAMMA_1 if mutation == GAMMA_SLOT else GAMMA_2]
    dy[5] = sign * gamma2 * (psi12 * v1 + psi22 * v2) * sigma
    if mutation == NEAR_BARRIER_SLOW and min(gap1, gap2) < NEAR_SLOW_GAP:
        for i in range(6):
            dy[i] *= 0.5  # a planted defect of the harness (verification.fastpath._mutants)
    if want_signals:
        # V2 of eq. (24) with the true masses: v^T Mx v = (J^-1 v)^T M (J^-1 v).
        jv1 = (j22 * v1 - j12 * v2) / det
        jv2 = (j11 * v2 - j21 * v1) / det
        kinetic = 0.5 * (m11 * jv1 * jv1 + 2.0 * m12 * jv1 * jv2 + m22 * jv2 * jv2)
        v_1 = _energy(design, xi1, xi2, log_om1, log_om2, gap1, gap2, gap_coordinates)
        tilde1, tilde2 = th1 - m1, th2 - m2
        adaptive = 0.5 * (tilde1 * tilde1 / params[GAMMA_1] + tilde2 * tilde2 / params[GAMMA_2])
        if gap_coordinates:
            # The signals at the state, not against the rescaled time: g and tau without sigma
            # (infinite where sigma underflows), the distances to the barrier exact.
            g1, g2 = _unscaled(g1, sigma), _unscaled(g2, sigma)
            tau1, tau2 = _unscaled(tau1, sigma), _unscaled(tau2, sigma)
            room1 = (
                (kc1 - r1 - kb1) + math.exp(la1) if x1 >= 0.0 else (kc1 + r1 - ka1) + math.exp(lb1)
            )
            room2 = (
                (kc2 - r2 - kb2) + math.exp(la2) if x2 >= 0.0 else (kc2 + r2 - ka2) + math.exp(lb2)
            )
        else:
            room1, room2 = kc1 - abs(x1), kc2 - abs(x2)
        # The field's absolute evaluation: every term of every sum taken by its size, through
        # v, the regressor and the forces, each division by a determinant with its condition
        # (the rounding of the sums that form it, over its size). It bounds what the rounding
        # of the operations themselves can change in the field (field_rounding).
        inv = (abs(j11 * j22) + abs(j12 * j21)) / (det * det)
        vs1 = abs(j11 * w1) + abs(j12 * w2) + as1
        vs2 = abs(j21 * w1) + abs(j22 * w2) + as2
        was1 = (abs(j22) * as1 + abs(j12) * as2) * inv
        was2 = (abs(j11) * as2 + abs(j21) * as1) * inv
        es1 = ads1 + abs(jd11) * was1 + abs(jd12) * was2
        es2 = ads2 + abs(jd21) * was1 + abs(jd22) * was2
        us1 = (abs(j22) * es1 + abs(j12) * es2) * inv
        us2 = (abs(j11) * es2 + abs(j21) * es1) * inv
        ns1 = abs(b11) * us1 + abs(b12) * us2 + abs(h) * (abs(w2) * was1 + abs(w12) * was2)
        ns2 = abs(b12) * us1 + abs(b22) * us2 + abs(h) * abs(w1) * was1
        ps11, ps21 = abs(j22) * l1 * l1 * us1 * inv, abs(j12) * l1 * l1 * us1 * inv
        ps12 = (abs(j22) * ns1 + abs(j21) * ns2) * inv
        ps22 = (abs(j11) * ns2 + abs(j12) * ns1) * inv
        fs1 = abs(kv1) * vs1 + ps11 * abs(th1) + ps12 * abs(th2) + abs(g1)
        fs2 = abs(kv2) * vs2 + ps21 * abs(th1) + ps22 * abs(th2) + abs(g2)
        rs1 = abs(j11) * fs1 + abs(j21) * fs2 + m2 * abs(h) * (abs(w2 * w1) + abs(w12 * w2))
        rs2 = abs(j12) * fs1 + abs(j22) * fs2 + m2 * abs(h) * w1 * w1
        mass = (abs(m11 * m22) + m12 * m12) / (mdet * mdet)
        gain = abs(sign)
        row = (
            x1, x2, xdot1, xdot2, r1, r2, z1, z2, xi1, xi2, ka1, ka2, kb1, kb2,
            kc1, kc2, a1, a2, v1, v2, tau1, tau2, g1, g2,
            gap1, gap2, room1, room2,
            abs(dy[0]), abs(dy[1]),
            (abs(m22) * rs1 + abs(m12) * rs2) * mass,
            (abs(m11) * rs2 + abs(m12) * rs1) * mass,
            gain * params[GAMMA_1] * (ps11 * vs1 + ps21 * vs2),
            gain * params[GAMMA_2] * (ps12 * vs1 + ps22 * vs2),
            v_1, v_1 + kinetic + adaptive,
            m11 * jv1 + m12 * jv2, m12 * jv1 + m22 * jv2,
            tilde1 / params[GAMMA_1], tilde2 / params[GAMMA_2],
        )  # fmt: skip
        for i in range(len(row)):
            signals[i] = row[i]
    for i in range(6):
        if not math.isfinite(dy[i]):
            return _NONFINITE
    return OK


@numba.njit(cache=True)
def rhs(
    t: float, y: Array, params: Array, reference: Array, kind: int, constraint: Array, dy: Array
) -> int:
    """:func:`evaluate` in the joint coordinates, without the signal row.

    This is the integrators' right-hand side.
    """
    signals, joint = _at_run_time(False), _at_run_time(JOINT)
    return evaluate(t, y, params, reference, kind, constraint, dy, dy, signals, joint)


@numba.njit(cache=True)
def signals_along(
    ts: Array,
    ys: Array,
    params: Array,
    reference: Array,
    kind: int,
    constraint: Array,
    coordinates: int = JOINT,
) -> Array:
    """Rows of :data:`SIGNALS` at every ``(ts[k], ys[k])``; ``nan`` rows outside the domain."""
    out = np.full((ts.size, _N_SIGNALS), np.nan)
    dy = np.empty(ys.shape[1])
    signals = _at_run_time(True)
    for k in range(ts.size):
        evaluate(
            ts[k], ys[k], params, reference, kind, constraint, dy, out[k], signals, coordinates
        )
    return out


@numba.njit(cache=True)
def inside_region_along(
    ts: Array, ys: Array, params: Array, reference: Array, kind: int, constraint: Array
) -> bool:
    """Whether ``|x_i| < kc_i`` at every ``(ts[k], ys[k])`` in the joint coordinates.

    This is the comparison the signals of :func:`signals_along` give, from ``x`` and ``kc``
    formed by the same operations as :func:`evaluate`'s, without the rest of the row.
    """
    l1, l2, bx, by = params[L1], params[L2], params[BASE_X], params[BASE_Y]
    for k in range(ts.size):
        q1, q2 = ys[k, 0], ys[k, 1]
        (a, b) = _frame(ts[k], params, reference, kind, constraint)
        x1 = bx + l1 * math.cos(q1) + l2 * math.cos(q1 + q2)
        x2 = by + l1 * math.sin(q1) + l2 * math.sin(q1 + q2)
        if not (abs(x1) < a[3] and abs(x2) < b[3]):
            return False
    return True


#: The columns of :func:`approach_profile`'s rows.
APPROACH_COLUMNS: tuple[str, ...] = (
    "log_d",
    "d_dot",
    "d_ddot",
    "qddot",
    "theta_hat_dot",
    "u_other_dot",
)


@numba.njit(cache=True)
def approach_profile(
    t: float,
    y: Array,
    axis: int,
    offsets: Array,
    params: Array,
    reference: Array,
    kind: int,
    constraint: Array,
    out: Array,
) -> int:
    """The physical field along the rest of an approach to the barrier.

    It is taken at depths the joint angles cannot resolve.

    ``y = [u, qdot, theta_hat]`` is a state at ``t`` in the gap coordinates; row ``j`` of
    ``out`` describes it with ``u_axis`` moved ``offsets[j] >= 0`` further toward the barrier it
    is on the side of (``sign(u_axis)``), everything else unchanged, by the field against ``t``
    (:data:`PHYSICAL`): :data:`APPROACH_COLUMNS`, the logarithm of the distance ``d`` (m) to
    that barrier (``k_b - z`` or ``k_a + z``, exact however small), its first and second
    derivatives ``d_dot`` (m/s) and ``d_ddot`` (m/s^2) under the closed loop, and the largest
    rate of the other components (``|qddot_i|``, ``|theta_hat_dot_i|``, ``|u_dot|`` of the
    other axis), ``inf`` where the field passes the double range. Returns how many rows are
    filled: it stops at the first depth where the field is undefined or cannot be evaluated
    (:data:`_UNRESOLVED`), and after the first row that is not finite (the axis' own ``u_dot``
    against ``t``, infinite at such depths, is not among the columns).
    """
    l1, l2, bx, by = params[L1], params[L2], params[BASE_X], params[BASE_Y]
    elbow = params[ELBOW_SLOT]
    a, b = _frame(t, params, reference, kind, constraint)
    frame = a if axis == 0 else b
    rd, rdd, ka, kb, kad, kbd, kadd, kbdd = (
        frame[1], frame[2], frame[4], frame[5], frame[6], frame[7], frame[8], frame[9],
    )  # fmt: skip
    half = 0.5 * (ka + kb)
    toward = 1.0 if y[axis] > 0.0 else -1.0
    state = y.copy()
    dy = np.empty(y.size)
    row = np.empty(_N_SIGNALS)
    signals, physical = _at_run_time(True), _at_run_time(PHYSICAL)
    for j in range(offsets.size):
        state[axis] = y[axis] + toward * offsets[j]
        status = evaluate(t, state, params, reference, kind, constraint, dy, row, signals, physical)
        if status in (_OUTSIDE, _UNRESOLVED):
            return j
        q1, q2 = _inverse_kinematics(row[0], row[1], l1, l2, bx, by, elbow)
        w1, w2 = state[2], state[3]
        s1, c1 = math.sin(q1), math.cos(q1)
        s12, c12 = math.sin(q1 + q2), math.cos(q1 + q2)
        w12 = w1 + w2
        if axis == 0:
            jw = (-l1 * s1 - l2 * s12) * dy[2] - l2 * s12 * dy[3]
            jdw = (-l1 * c1 * w1 - l2 * c12 * w12) * w1 - l2 * c12 * w12 * w2
        else:
            jw = (l1 * c1 + l2 * c12) * dy[2] + l2 * c12 * dy[3]
            jdw = (-l1 * s1 * w1 - l2 * s12 * w12) * w1 - l2 * s12 * w12 * w2
        z_dot = row[2 + axis] - rd
        z_ddot = jw + jdw - rdd
        log_below, log_above = _log_rooms(state[axis], half)
        if toward > 0.0:
            out[j, 0], out[j, 1], out[j, 2] = log_above, kbd - z_dot, kbdd - z_ddot
        else:
            out[j, 0], out[j, 1], out[j, 2] = log_below, kad + z_dot, kadd + z_ddot
        out[j, 3] = max(abs(dy[2]), abs(dy[3]))
        out[j, 4] = max(abs(dy[4]), abs(dy[5]))
        out[j, 5] = abs(dy[1 - axis])
        # u_dot of the axis itself is infinite this deep against t (it is not needed): only
        # the columns decide whether the row is finite.
        finite = True
        for i in range(out.shape[1]):
            if not math.isfinite(out[j, i]):
                out[j, i] = math.inf
                finite = False
        if not finite:
            return j + 1
    return offsets.size


@numba.njit(cache=True)
def joint_states(
    ts: Array, ys: Array, params: Array, reference: Array, kind: int, constraint: Array
) -> Array:
    """The states ``[q, qdot, theta_hat]`` of states ``[u, qdot, theta_hat]``.

    The states ``[u, qdot, theta_hat]`` are in the gap coordinates; ``q`` is rounded: it cannot
    carry the distance to the barrier that ``u`` does.
    """
    out = ys.copy()
    dy = np.empty(ys.shape[1])
    row = np.empty(_N_SIGNALS)
    l1, l2, bx, by = params[L1], params[L2], params[BASE_X], params[BASE_Y]
    elbow = params[ELBOW_SLOT]
    signals, gap = _at_run_time(True), _at_run_time(GAP)
    for k in range(ts.size):
        evaluate(ts[k], ys[k], params, reference, kind, constraint, dy, row, signals, gap)
        out[k, 0], out[k, 1] = _inverse_kinematics(row[0], row[1], l1, l2, bx, by, elbow)
    return out


@numba.njit(cache=True)
def v2_step_tolerance(
    ts: Array,
    ys: Array,
    params: Array,
    reference: Array,
    kind: int,
    constraint: Array,
    errors: Array,
    in_gap: NDArray[np.bool_],
) -> Array:
    """``sum_i |dV2/dy_i| errors[k, i]`` at every state: a state error's first-order effect on V2.

    ``ys[k]`` is the state in the coordinates it was integrated in, the gap coordinates where
    ``in_gap[k]``, and ``errors[k]`` the local error of the step that ended there (committed
    or allowed; see :class:`verification.simulation.Trace`), in the same coordinates. ``V2``
    depends on ``qdot`` and ``theta_hat`` through quadratic forms whose gradients the kernel
    computes exactly (:data:`SIGNALS`); along the position (``q``, or ``u``: through ``x``,
    ``J`` and ``M``) the gradient is taken by forward differences (backward next to the
    barrier): first-order accurate, which is enough for a tolerance. ``nan`` where ``V2`` or its
    gradient is undefined: the state, or both of its neighbours along one coordinate, outside
    the barrier's domain.
    """
    n = ys.shape[1]
    out = np.empty(ts.size)
    dy = np.empty(n)
    row = np.empty(_N_SIGNALS)
    y = np.empty(n)
    value = _V2  # the four exact partial derivatives follow it
    signals = _at_run_time(True)
    for k in range(ts.size):
        y[:] = ys[k]
        mode = GAP if in_gap[k] else JOINT
        if (
            evaluate(ts[k], y, params, reference, kind, constraint, dy, row, signals, mode)
            == _OUTSIDE
        ):
            out[k] = np.nan
            continue
        centre = row[value]
        total = 0.0
        for i in range(2, n):
            total += abs(row[value + i - 1]) * errors[k, i]
        for i in range(2):
            h = 1e-7 * max(1.0, abs(ys[k, i]))
            y[i] = ys[k, i] + h
            status = evaluate(ts[k], y, params, reference, kind, constraint, dy, row, signals, mode)
            if status == _OUTSIDE:
                h = -h
                y[i] = ys[k, i] + h
                status = evaluate(
                    ts[k], y, params, reference, kind, constraint, dy, row, signals, mode
                )
            y[i] = ys[k, i]
            if status == _OUTSIDE:
                total = np.nan
                break
            total += abs((row[value] - centre) / h) * errors[k, i]
        out[k] = total
    return out


#: Units in the last place by which :func:`field_rounding` moves each input.
FIELD_ULPS = 4.0
#: The longest chain of floating-point operations from the state to a component of the field:
#: 28 for ``theta_hat_dot`` (sines and cosines, J, its determinant, J^-1 alpha, e, u, n, psi,
#: psi^T v, Gamma), rounded up. Each rounds by at most ``eps`` of its result, so the field's
#: own rounding is at most ``FIELD_DEPTH eps`` of its absolute evaluation (Higham, Accuracy and
#: Stability of Numerical Algorithms, 3.1).
FIELD_DEPTH = 32.0
#: In the gap coordinates the kernel forms the rescaled coupling as ``e^(A - B)``, ``A = log
#: sigma`` and ``B`` the log of the shape's room (``log(1 - xi^2)`` or the log rooms), each a
#: sum of a few logarithms of magnitude up to ``|log sigma| + 2``: the difference rounds by
#: at most ``EXPONENT_ULPS eps (|log sigma| + 2)`` absolutely (eight roundings of such
#: magnitudes), which the exponential turns into as much relative error. Only in
#: :data:`GAP`, where it is not covered by the inputs' rounding: ``u`` enters through it
#: with a slope near zero. Derivation: docs/explanation/tolerances.md.
EXPONENT_ULPS = 8.0


@numba.njit(cache=True)
def _difference(
    t: float,
    y: Array,
    j: int,
    h: float,
    params: Array,
    reference: Array,
    kind: int,
    constraint: Array,
    centre: Array,
    out: Array,
    coordinates: int,
    first: float = 1.0,
) -> bool:
    """The difference ``(f(input_j + h) - f) / h`` into ``out`` (``j = len(y)``: the time).

    It is taken backward when the forward neighbour leaves the barrier's domain (``first = -1``:
    backward first); ``False`` when both do. ``f`` is :func:`evaluate`'s field in
    ``coordinates``.
    """
    n = y.size
    shifted = np.empty(n)
    signals = _at_run_time(False)
    for sign in (first, -first):
        moved = y.copy()
        when = t
        if j < n:
            moved[j] += sign * h
        else:
            when += sign * h
        status = evaluate(
            when, moved, params, reference, kind, constraint, shifted, shifted, signals,
            coordinates,
        )  # fmt: skip
        if status == OK:
            for i in range(n):
                out[i] = (shifted[i] - centre[i]) / (sign * h)
            return True
    return False


@numba.njit(cache=True)
def field_rounding(
    ts: Array,
    ys: Array,
    params: Array,
    reference: Array,
    kind: int,
    constraint: Array,
    ulps: float,
    coordinates: int,
) -> tuple[Array, Array]:
    """The field at every ``(ts[k], ys[k])`` and a bound of what rounding alone can change in it.

    In ``coordinates``: :data:`JOINT` (``ys`` holds ``[q, qdot, theta_hat]``), or :data:`GAP`
    (``[u, qdot, theta_hat]``, the field against the rescaled time, whose ``sizes`` are the
    physical ones times ``sigma``): the same bound, the inputs being ``u`` instead of ``q``,
    and the rounding of the rescaled coupling's exponent (:data:`EXPONENT_ULPS`) besides.
    Where ``sigma`` underflows the sizes are not defined, and neither is the bound.

    Two implementations of the same equations differ by rounding: by about the field's change
    under a move of each input by ``ulps`` units in its last place, plus the rounding of the
    operations themselves, at most ``FIELD_DEPTH eps`` of the absolute evaluation ``size_i``
    (the ``size`` signals of :data:`SIGNALS`, at least ``|f_i|``):

        bound_i = ulps eps (sum_j |df_i/dy_j| max(1, |y_j|) + |df_i/dt| max(1, t))
                  + FIELD_DEPTH eps size_i.

    The partial derivatives are difference quotients (backward next to the barrier) from a
    step of ``1e-7`` relative, cut by 4 until two successive quotients agree within a quarter,
    at most eight times; the larger of that quotient and the backward one at the final step is
    taken, since at ``z_i = 0`` the field has a kink. ``nan`` rows where the field or a partial
    derivative is undefined.

    Derivation: docs/explanation/tolerances.md.
    """
    n = ys.shape[1]
    count = ts.size
    field = np.full((count, n), np.nan)
    bound = np.full((count, n), np.nan)
    centre = np.empty(n)
    coarse = np.empty(n)
    fine = np.empty(n)
    total = np.empty(n)
    row = np.empty(_N_SIGNALS)
    eps = 2.220446049250313e-16
    signals, where = _at_run_time(True), _at_run_time(coordinates)
    for k in range(count):
        y = ys[k].copy()
        t = ts[k]
        if evaluate(t, y, params, reference, kind, constraint, centre, row, signals, where) != OK:
            continue
        sigma, exponent = 1.0, 0.0
        if coordinates == GAP:
            log_sigma = 0.0
            for u in (y[0], y[1]):
                log_sigma += math.log(4.0) - _log1pexp(2.0 * u) - _log1pexp(-2.0 * u)
            sigma = math.exp(log_sigma)
            exponent = EXPONENT_ULPS * eps * (abs(log_sigma) + 2.0)
        total[:] = 0.0
        defined = True
        for j in range(n + 1):
            scale = max(1.0, abs(y[j])) if j < n else max(1.0, abs(t))
            h = 1e-7 * scale
            defined = _difference(
                t, y, j, h, params, reference, kind, constraint, centre, coarse, where
            )
            for _ in range(8):
                if not defined:
                    break
                h *= 0.25
                defined = _difference(
                    t, y, j, h, params, reference, kind, constraint, centre, fine, where
                )
                settled = True
                for i in range(n):
                    size = max(abs(coarse[i]), abs(fine[i]))
                    if abs(fine[i] - coarse[i]) > 0.25 * size:
                        settled = False
                    coarse[i] = size
                if settled:
                    break
                coarse[:] = fine
            if not defined:
                break
            # At a kink (z_i = 0, where g's slope jumps from 1/k_a^2 to 1/k_b^2) a rounding of
            # the input may move it to either side: the larger one-sided slope bounds both.
            if _difference(
                t, y, j, h, params, reference, kind, constraint, centre, fine, where, -1.0
            ):
                for i in range(n):
                    coarse[i] = max(abs(coarse[i]), abs(fine[i]))
            for i in range(n):
                total[i] += abs(coarse[i]) * scale
        if not defined:
            continue
        for i in range(n):
            field[k, i] = centre[i]
            size = max(abs(centre[i]), sigma * row[_SIZES + i])
            bound[k, i] = ulps * eps * total[i] + (FIELD_DEPTH * eps + exponent) * size
    return field, bound


#: A step across z_i = 0 is cut to end past the crossing by at most this share of itself...
KINK_SLIVER = 1e-6
#: ... or this length relative to max(1, t), whichever is longer.
KINK_STEP = 1e-9


@numba.njit(cache=True, inline="always")
def _tracking_error(
    t: float, q1: float, q2: float, params: Array, reference: Array
) -> tuple[float, float]:
    """``z = x - xd`` at ``t`` and the joint angles ``q``.

    That is the forward kinematics of (39) less the reference.
    """
    l1, l2, bx, by = params[L1], params[L2], params[BASE_X], params[BASE_Y]
    x1 = bx + l1 * math.cos(q1) + l2 * math.cos(q1 + q2)
    x2 = by + l1 * math.sin(q1) + l2 * math.sin(q1 + q2)
    r1, _, _ = _sinusoid(t, reference[0], reference[2], reference[4], reference[6])
    r2, _, _ = _sinusoid(t, reference[1], reference[3], reference[5], reference[7])
    return x1 - r1, x2 - r2


@numba.njit(cache=True)
def _gap_tracking_error(
    t: float, u1: float, u2: float, params: Array, reference: Array, kind: int, constraint: Array
) -> tuple[float, float]:
    """``z = c + h tanh(u)`` at ``t``, per axis, in the gap coordinates."""
    a, b = _frame(t, params, reference, kind, constraint)
    z1 = 0.5 * (a[5] - a[4]) + 0.5 * (a[4] + a[5]) * math.tanh(u1)
    z2 = 0.5 * (b[5] - b[4]) + 0.5 * (b[4] + b[5]) * math.tanh(u2)
    return z1, z2


# Dormand-Prince 5(4) tableau (Hairer, Norsett & Wanner, Table II.5.2).
_C = np.array([0.0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1.0, 1.0])
_A = np.array(
    [
        [0, 0, 0, 0, 0, 0],
        [1 / 5, 0, 0, 0, 0, 0],
        [3 / 40, 9 / 40, 0, 0, 0, 0],
        [44 / 45, -56 / 15, 32 / 9, 0, 0, 0],
        [19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729, 0, 0],
        [9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656, 0],
        [35 / 384, 0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84],
    ]
)
# Fifth-order weights minus fourth-order weights: the local error estimate.
_E = np.array([71 / 57600, 0, -71 / 16695, 71 / 1920, -17253 / 339200, 22 / 525, -1 / 40])
# The quartic continuous extension of the pair (scipy's ``RK45.P``, Shampine 1986): the state
# at theta of a step is y + h sum_j k_j sum_r P[j, r] theta^(r + 1).
_P = np.array(
    [
        [1, -8048581381 / 2820520608, 8663915743 / 2820520608, -12715105075 / 11282082432],
        [0, 0, 0, 0],
        [0, 131558114200 / 32700410799, -68118460800 / 10900136933, 87487479700 / 32700410799],
        [0, -1754552775 / 470086768, 14199869525 / 1410260304, -10690763975 / 1880347072],
        [0, 127303824393 / 49829197408, -318862633887 / 49829197408, 701980252875 / 199316789632],
        [0, -282668133 / 205662961, 2019193451 / 616988883, -1453857185 / 822651844],
        [0, 40617522 / 29380423, -110615467 / 29380423, 69997945 / 29380423],
    ]
)


@numba.njit(cache=True, inline="always")
def _dense(y: Array, k: Array, h: float, theta: float, i: int) -> float:
    """Component ``i`` of the step's continuous extension at ``theta`` of it.

    It is ``y_i + h sum_j k_ji b_j(theta)`` with the quartic weights ``b_j(theta) = sum_r P_jr
    theta^(r+1)`` of :data:`_P`.
    """
    acc = 0.0
    for j in range(7):
        acc += k[j, i] * (
            theta * (_P[j, 0] + theta * (_P[j, 1] + theta * (_P[j, 2] + theta * _P[j, 3])))
        )
    return float(y[i] + h * acc)


@numba.njit(cache=True)
def _dense_error(
    gap: bool,
    axis: int,
    t: float,
    h: float,
    y: Array,
    k: Array,
    theta: float,
    params: Array,
    reference: Array,
    kind: int,
    constraint: Array,
) -> float:
    """``z_axis`` on the step's continuous extension at ``theta`` of it."""
    if gap:
        z1, z2 = _gap_tracking_error(
            _dense(y, k, h, theta, 0), _dense(y, k, h, theta, 1), _dense(y, k, h, theta, 2),
            params, reference, kind, constraint,
        )  # fmt: skip
    else:
        q1, q2 = _dense(y, k, h, theta, 1), _dense(y, k, h, theta, 2)
        z1, z2 = _tracking_error(t + theta * h, q1, q2, params, reference)
    return float(z1 if axis == 0 else z2)


#: Iterations of the search for a crossing on a step's continuous extension; it ends sooner
#: once the bracket is narrower than :data:`CROSSING_WIDTH` of the step.
CROSSING_ITERATIONS = 60
CROSSING_WIDTH = 1e-12


@numba.njit(cache=True)
def _crossing(
    gap: bool,
    t: float,
    h: float,
    y: Array,
    y_new: Array,
    k: Array,
    params: Array,
    reference: Array,
    kind: int,
    constraint: Array,
) -> float:
    """The fraction of a step at which some ``z_i`` first changes sign, else 1.

    ``y`` and ``y_new`` are the integrator's states ``[t, position, qdot, theta_hat]`` at the
    step's ends, ``k`` its seven stages; in the joint coordinates the step runs from ``t`` to
    ``t + h``, in the gap coordinates from ``y[0]`` to ``y_new[0]``. A ``z_i`` whose sign
    differs at the ends is followed on the step's continuous extension (:func:`_dense`, of
    order four: scipy's ``RK45`` dense output), whose root is bracketed by the Illinois
    variant of false position: a step cut there ends where the extension crosses, not where
    the straight line between the ends does.
    """
    if gap:
        a1, a2 = _gap_tracking_error(y[0], y[1], y[2], params, reference, kind, constraint)
        b1, b2 = _gap_tracking_error(
            y_new[0], y_new[1], y_new[2], params, reference, kind, constraint
        )
    else:
        a1, a2 = _tracking_error(t, y[1], y[2], params, reference)
        b1, b2 = _tracking_error(t + h, y_new[1], y_new[2], params, reference)
    fraction = 1.0
    for axis in range(2):
        a, b = (a1, b1) if axis == 0 else (a2, b2)
        if (a > 0.0) == (b > 0.0) or a == b:
            continue
        low, high, f_low, f_high = 0.0, 1.0, a, b
        side = 0
        for _ in range(CROSSING_ITERATIONS):
            theta = (low * f_high - high * f_low) / (f_high - f_low)
            if not low < theta < high:
                theta = 0.5 * (low + high)
            value = _dense_error(gap, axis, t, h, y, k, theta, params, reference, kind, constraint)
            if value == 0.0:
                low = high = theta
                break
            if (value > 0.0) == (f_low > 0.0):
                low, f_low = theta, value
                if side == -1:
                    f_high *= 0.5
                side = -1
            else:
                high, f_high = theta, value
                if side == 1:
                    f_low *= 0.5
                side = 1
            if high - low <= CROSSING_WIDTH:
                break
        fraction = min(fraction, high)
    return fraction


@numba.njit(cache=True)
def rescaled(
    y: Array, params: Array, reference: Array, kind: int, constraint: Array, dy: Array
) -> int:
    """The closed loop in the gap coordinates against a rescaled time ``s``.

    ``y = [t, u, qdot, theta_hat]``, ``dt/ds = sigma = sech^2(u_1) sech^2(u_2)`` and ``dy/ds =
    sigma dy/dt``.

    Near a barrier the closed loop is fast on the scale of the distance to it: the coupling
    ``g`` grows like ``1 / (1 - xi^2)``, and so do ``qddot`` and ``u_dot``. ``sigma`` shrinks
    like ``1 - xi^2`` (``sech^2(u) = (k_a + z)(k_b - z) / h^2``), so against ``s`` the field stays
    of the size it has far from the barrier (:func:`evaluate` forms ``sigma g`` and ``sigma
    u_dot`` from logarithms), and an approach is resolved however close it comes, where steps
    in ``t`` could not get shorter than ``t``'s own spacing (``2e-18`` s at ``t = 0.01`` s). A
    bounce is a smooth turn of ``u``; a crossing is ``u`` growing without bound while ``t``
    converges: a finite-time blow-up of ``u``. Returns :func:`evaluate`'s status.
    """
    signals, gap = _at_run_time(False), _at_run_time(GAP)
    status = evaluate(
        y[0], y[1:], params, reference, kind, constraint, dy[1:], dy[1:], signals, gap
    )
    log_sigma = 0.0
    for u in (y[1], y[2]):
        log_sigma += math.log(4.0) - _log1pexp(2.0 * u) - _log1pexp(-2.0 * u)
    dy[0] = math.exp(log_sigma)
    return status


@numba.njit(cache=True)
def to_gap(
    t: float, y: Array, params: Array, reference: Array, kind: int, constraint: Array, out: Array
) -> None:
    """``out = [t, u, qdot, theta_hat]`` for the state ``y = [q, qdot, theta_hat]`` at ``t``.

    ``u_i = 1/2 log((k_a + z_i) / (k_b - z_i))``, which inverts ``z = c + h tanh(u)``.
    """
    a, b = _frame(t, params, reference, kind, constraint)
    z1, z2 = _tracking_error(t, y[0], y[1], params, reference)
    out[0] = t
    out[1] = 0.5 * math.log((a[4] + z1) / (a[5] - z1))
    out[2] = 0.5 * math.log((b[4] + z2) / (b[5] - z2))
    for i in range(2, y.size):
        out[i + 1] = y[i]


@numba.njit(cache=True, inline="always")
def _put(target: Array, source: Array, at: int) -> None:
    """``target[at : at + source.size] = source``, as a loop.

    A loop, because numba compiles a slice assignment from an array with the formatting of its
    shape-mismatch message, which lengthens the kernel's compilation
    (docs/explanation/performance.md).
    """
    for i in range(source.size):
        target[at + i] = source[i]


@numba.njit(cache=True)
def _switch(
    t: float,
    h: float,
    y: Array,
    work: Array,
    k: Array,
    params: Array,
    reference: Array,
    kind: int,
    constraint: Array,
) -> tuple[bool, float, float]:
    """Turn the integrator's state at ``t`` into the gap coordinates against the rescaled time.

    The state ``y = [., q, qdot, theta_hat]`` becomes ``[t, u, qdot, theta_hat]`` and ``k[0]``
    its rescaled field (:func:`rescaled`); the step ``h`` in ``t`` becomes the step in ``s``
    that covers the same time. Returns ``(switched, s, h)``; nothing changes if the field is not
    defined there.
    """
    to_gap(t, y[1:], params, reference, kind, constraint, work)
    if rescaled(work, params, reference, kind, constraint, k[0]) != OK:
        rhs(t, y[1:], params, reference, kind, constraint, k[0, 1:])
        return False, 0.0, h
    if not k[0, 0] > 0.0:  # dt/ds underflowed: s would not resolve t
        rhs(t, y[1:], params, reference, kind, constraint, k[0, 1:])
        return False, 0.0, h
    _put(y, work, 0)
    return True, t, h / k[0, 0]


@numba.njit(cache=True)
def _error_norm(err: Array, y: Array, y_new: Array, rtol: float, atol: float, lo: int) -> float:
    """The RMS of ``err / (atol + rtol max(|y|, |y_new|))`` over the components from ``lo``."""
    total = 0.0
    for i in range(lo, y.size):
        scale = atol + rtol * max(abs(y[i]), abs(y_new[i]))
        total += (err[i] / scale) ** 2
    return math.sqrt(total / (y.size - lo))


@numba.njit(cache=True, inline="always")
def smooth_field(params: Array) -> bool:
    """Whether the field is one analytic field across ``z_i = 0``.

    With constant limits ``k_a = k_b = K`` (rates zero) both sides evaluate the same
    expressions, so there is no kink to cut at. A mutant or a plug-in's shape may have one
    there.
    """
    return bool(
        params[LIMITS_SLOT] == LIMITS_CONSTANT
        and params[DESIGN_SLOT] != PLUGIN
        and params[MUTATION_SLOT] == 0.0
    )


@numba.njit(cache=True, inline="always")
def analytic_field(params: Array) -> bool:
    """Whether the field is analytic everywhere: :func:`smooth_field`, and no torque limit.

    A limit the law exceeds cuts the torque at the plant, a kink wherever ``|tau_i|`` crosses
    it, which a high-order pair's error estimate does not see.
    """
    return smooth_field(params) and params[TORQUE_1] == math.inf and params[TORQUE_2] == math.inf


@numba.njit(cache=True)
def integrate(
    y0: Array,
    horizon: float,
    params: Array,
    reference: Array,
    kind: int,
    constraint: Array,
    rtol: float,
    atol: float,
    max_steps: int,
    max_state: float,
    stop: float,
    region: bool,
) -> tuple[int, Array, Array, Array, int, int, int, int]:
    """Integrate the closed loop on ``[0, horizon]`` and keep every accepted step.

    The run ends (``COMPLETED``) at the first accepted step at or past ``stop`` when
    ``stop < horizon``: its steps are the first steps of the whole run, not those of a run
    whose horizon is ``stop``. With ``region``, it ends (``LEFT_REGION``) at the initial state
    or the first accepted step in the joint coordinates at which ``|x_i| < kc_i`` fails
    (:func:`inside_region_along`), having taken the same steps until then: for a caller that
    needs to know only whether the run stays in the region.

    A trial step is rejected when its error estimate exceeds the tolerance or when any stage
    leaves the barrier's domain; the step is then cut. A trial step across ``z_i = 0``, where
    the field has a kink (unless the design is a built-in one with constant limits ``k_a =
    k_b``, whose two sides are one analytic field, and no mutation is planted), is cut before
    its error test to end at most a sliver past the crossing (:func:`_crossing`), and the step
    size it interrupted is taken up again after it. The run starts in the joint coordinates
    ``[q, qdot, theta_hat]`` against ``t``. The first time a stage leaves the barrier's domain
    (the run is then within a step of a barrier) it goes on from its last accepted state in the
    gap coordinates against the rescaled time of :func:`rescaled`, in which ``q`` no longer
    limits how close to the barrier it can follow the solution; ``t`` is then a component of the
    state, and the last step is aimed at the horizon. A run ends early when the step size
    underflows (``BARRIER_REACHED`` if the last failure was the barrier,
    ``RESOLUTION_REACHED`` if it was a stage closer to the barrier than the field can be
    evaluated, else ``STEP_UNDERFLOW``; the run ends at its last accepted state), when the
    state exceeds ``max_state`` or turns non-finite (``DIVERGED``), or after ``max_steps``
    trial steps (``BUDGET_EXHAUSTED``).

    Returns
    -------
    status, t, y, errors, accepted, rejected, evaluations, switched
        ``y[k]`` is the state at ``t[k]`` in the coordinates it was integrated in: ``[q,
        qdot, theta_hat]`` before row ``switched``, ``[u, qdot, theta_hat]`` from it on
        (``switched = -1``: never). ``errors[k]`` is the magnitude of the embedded local error
        estimate of the step that ended at ``t[k]``, per component (zero at ``t[0]``).
    """
    if int(params[MUTATION_SLOT]) == HALF_HORIZON:
        horizon = 0.5 * horizon  # a planted defect of the harness (verification.fastpath._mutants)
        stop = min(stop, horizon)
    n = y0.size
    m = n + 1
    capacity = 1024
    ts = np.empty(capacity)
    ys = np.empty((capacity, n))
    es = np.zeros((capacity, n))
    ts[0] = 0.0
    _put(ys[0], y0, 0)
    count = 1
    # The integrator's state is [t, position, qdot, theta_hat]: t is the independent variable
    # in the joint coordinates (y[0] unused, lo = 1), a component in the gap coordinates.
    k = np.zeros((7, m))
    y = np.zeros(m)
    _put(y, y0, 1)
    y_stage = np.zeros(m)
    y_new = np.zeros(m)
    err = np.zeros(m)
    t = 0.0
    s = 0.0
    gap = False
    lo = 1
    switched = -1
    barrier = params[BARRIER_SLOT] != 0.0
    evaluations = 1
    first = rhs(t, y[1:], params, reference, kind, constraint, k[0, 1:])
    if first != OK:
        code = BARRIER_REACHED if first == _OUTSIDE else DIVERGED
        return code, ts[:1], ys[:1], es[:1], 0, 0, 1, switched
    if region and not inside_region_along(ts[:1], ys[:1], params, reference, kind, constraint):
        return LEFT_REGION, ts[:1], ys[:1], es[:1], 0, 0, 1, switched

    # Initial step from the size of the derivative (Hairer, Norsett & Wanner, II.4).
    d0 = _error_norm(y, y, y, rtol, atol, lo)
    d1 = _error_norm(k[0], y, y, rtol, atol, lo)
    h = 1e-6 if d0 < 1e-5 or d1 < 1e-5 else 0.01 * d0 / d1
    h = min(h, horizon)
    accepted = 0
    rejected = 0
    status = COMPLETED
    last_failure = OK
    interrupted = 0.0  # the step size a cut at a crossing interrupted (0: none)
    kinked = not smooth_field(params)
    while t < horizon and t < stop:
        if accepted + rejected >= max_steps:
            status = BUDGET_EXHAUSTED
            break
        # Underflow only when rejections cut the step, not when the horizon is just close.
        underflow = h < 1e-14 * max(1.0, s if gap else t) and (gap or h < horizon - t)
        if underflow and barrier and not gap:
            # The joint coordinates cannot follow the run any closer to the barrier: go on in
            # the gap coordinates from the last accepted state, at the same step in time.
            gap, s, h = _switch(t, h, y, y_new, k, params, reference, kind, constraint)
            evaluations += 1
            if gap:
                lo, switched = 0, count
                continue
        if underflow:
            status = STEP_UNDERFLOW
            if last_failure == _OUTSIDE:
                status = BARRIER_REACHED
            elif last_failure == _UNRESOLVED:
                status = RESOLUTION_REACHED
            break
        if not gap and t + h > horizon:
            h = horizon - t
        stage_status = OK
        for stage in range(1, 7):
            for i in range(lo, m):
                acc = 0.0
                for j in range(stage):
                    acc += _A[stage, j] * k[j, i]
                y_stage[i] = y[i] + h * acc
            if gap:
                stage_status = rescaled(y_stage, params, reference, kind, constraint, k[stage])
            else:
                stage_status = rhs(
                    t + _C[stage] * h, y_stage[1:], params, reference, kind, constraint,
                    k[stage, 1:],
                )  # fmt: skip
            evaluations += 1
            if stage_status != OK:
                break
        if stage_status == _OUTSIDE and barrier and not gap:
            # Within a step of the barrier: go on in the gap coordinates from here.
            gap, s, h = _switch(t, 0.25 * h, y, y_new, k, params, reference, kind, constraint)
            evaluations += 1
            if gap:
                lo, switched = 0, count
                rejected += 1
                continue
        if stage_status != OK:
            last_failure = stage_status
            rejected += 1
            h *= 0.25
            continue
        for i in range(lo, m):
            y_new[i] = y_stage[i]
            acc = 0.0
            for j in range(7):
                acc += _E[j] * k[j, i]
            err[i] = h * acc
        norm = _error_norm(err, y, y_new, rtol, atol, lo)
        if not math.isfinite(norm):
            last_failure = OK
            rejected += 1
            h *= 0.25
            continue
        # The field has a kink where some z_i = 0 (g switches between k_a and k_b): a step
        # across it is cut to end just past the crossing, so that every step integrates a
        # smooth field but for a sliver of at most KINK_SLIVER of itself (or KINK_STEP), whose
        # kink error J (sliver)^2 / 2 is ~1e-12 of an uncut step's. The cut comes before the
        # error test, whose estimate on a step across the kink is not that of a smooth field;
        # it aims at half the sliver past the crossing on the step's continuous extension,
        # and the step size it interrupted is resumed once the crossing is behind.
        fraction = 1.0
        if kinked:
            fraction = _crossing(gap, t, h, y, y_new, k, params, reference, kind, constraint)
        sliver = max(KINK_SLIVER * h, KINK_STEP * max(1.0, t))
        if (1.0 - fraction) * h > sliver:
            rejected += 1
            interrupted = max(interrupted, h)
            h = max(h * fraction * (1.0 + 0.5 * KINK_SLIVER), sliver)
            continue
        if not norm <= 1.0:
            last_failure = OK
            rejected += 1
            h *= max(0.2, 0.9 * norm**-0.2)
            continue
        if gap and y_new[0] > horizon:
            # Aim the last step at the horizon: t is nearly linear in s over one step.
            if y_new[0] - horizon > 1e-12 * max(1.0, horizon):
                rejected += 1
                h *= min(0.999, max(0.1, (horizon - y[0]) / (y_new[0] - y[0])))
                continue
            y_new[0] = horizon
        if gap:
            s = s + h
            _put(y, y_new, 0)
            t = y[0]
        else:
            t = t + h
            for i in range(1, m):
                y[i] = y_new[i]
        _put(k[0], k[6], 0)
        accepted += 1
        if count == capacity:
            capacity *= 2
            grown_t = np.empty(capacity)
            grown_y = np.empty((capacity, n))
            grown_e = np.zeros((capacity, n))
            for row in range(count):
                grown_t[row] = ts[row]
                _put(grown_y[row], ys[row], 0)
                _put(grown_e[row], es[row], 0)
            ts, ys, es = grown_t, grown_y, grown_e
        ts[count] = t
        largest = 0.0
        for i in range(n):
            ys[count, i] = y[i + 1]
            es[count, i] = abs(err[i + 1])
            largest = max(largest, abs(y[i + 1]))
        count += 1
        if largest > max_state:
            status = DIVERGED
            break
        if region and not gap:
            last_t, last_y = ts[count - 1 : count], ys[count - 1 : count]
            if not inside_region_along(last_t, last_y, params, reference, kind, constraint):
                status = LEFT_REGION
                break
        h *= min(10.0, 0.9 * norm**-0.2) if norm > 0.0 else 10.0
        if fraction < 1.0:
            h = max(h, interrupted)
        interrupted = 0.0
    return status, ts[:count], ys[:count], es[:count], accepted, rejected, evaluations, switched
