"""DOP853 on the gap coordinates, compiled: the integrator of the barrier re-check.

The method is scipy's ``DOP853`` (the explicit 8(5,3) pair of Dormand and Prince, Hairer,
Norsett & Wanner II.10), with scipy's coefficients (:mod:`verification.fastpath._dop853_tableau`),
its error norm (``DOP853._estimate_error_norm``) and its step-size control
(``RungeKutta._step_impl``, ``select_initial_step``) as scipy has them, stepped over the
rescaled field of :func:`verification.fastpath._kernel.rescaled`. Compiled, because a re-check
through a run of repeated bounces takes tens of thousands of steps, which scipy's Python loop
makes slow (docs/explanation/performance.md). ``tests/verification`` checks it against scipy's
own ``DOP853`` on the same field.

Against the rescaled time ``s`` the run ends where ``t`` (the first component) reaches the
horizon: a step whose ``t`` would pass it by more than ``1e-12`` of it is cut by the ratio of
the remaining time to the step's (``t`` is nearly linear in ``s`` over one step) and tried again.

:func:`keeps_region` is the same method in the joint coordinates, for a feasible-set map's question
alone (whether a run keeps ``|x_i| < kc_i``) where the field is smooth: see its docstring.
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numpy.typing import NDArray

from verification.catalog import SHORT_RECHECK, SHORT_RECHECK_END
from verification.fastpath import _dop853_tableau as _coefficients
from verification.fastpath._kernel import (
    _UNRESOLVED,
    BARRIER_REACHED,
    BUDGET_EXHAUSTED,
    COMPLETED,
    DIVERGED,
    LEFT_REGION,
    MUTATION_SLOT,
    OK,
    RESOLUTION_REACHED,
    STEP_UNDERFLOW,
    analytic_field,
    inside_region_along,
    rescaled,
    rhs,
)

Array = NDArray[np.float64]

_STAGES = _coefficients.N_STAGES  # 12
_A = np.ascontiguousarray(_coefficients.A)
_B = np.ascontiguousarray(_coefficients.B)
_C = np.ascontiguousarray(_coefficients.C)
_E3 = np.ascontiguousarray(_coefficients.E3)
_E5 = np.ascontiguousarray(_coefficients.E5)
#: scipy's ``RungeKutta`` step-size control.
_SAFETY, _MIN_FACTOR, _MAX_FACTOR = 0.9, 0.2, 10.0
_EXPONENT = -1.0 / 8.0  # -1 / (error estimator order + 1)


@numba.njit(cache=True)
def _rms(values: Array) -> float:
    total = 0.0
    for v in values:
        total += v * v
    return math.sqrt(total / values.size)


@numba.njit(cache=True)
def _field(
    y: Array, params: Array, reference: Array, kind: int, constraint: Array, out: Array
) -> int:
    """The rescaled field into ``out``, and its status.

    The field is ``nan`` (which any error norm rejects) where undefined.
    """
    status = rescaled(y, params, reference, kind, constraint, out)
    if status != OK:
        out[:] = np.nan
    return status


@numba.njit(cache=True)
def _first_step(
    y: Array, f0: Array, rtol: float, atol: float, scale: Array, work: Array
) -> tuple[float, float]:
    """scipy's ``select_initial_step``, its first half.

    ``scale`` of ``y`` is filled in, and the trial step ``h0`` and ``d1`` (the RMS of the scaled
    field ``f0``) are returned.
    """
    for i in range(y.size):
        scale[i] = atol + abs(y[i]) * rtol
        work[i] = y[i] / scale[i]
    d0 = _rms(work)
    for i in range(y.size):
        work[i] = f0[i] / scale[i]
    d1 = _rms(work)
    return (1e-6 if d0 < 1e-5 or d1 < 1e-5 else 0.01 * d0 / d1), d1


@numba.njit(cache=True)
def _initial_step(h0: float, d1: float, f0: Array, f1: Array, scale: Array, work: Array) -> float:
    """``select_initial_step``, its second half, from the field ``f1`` at ``y + h0 f0``."""
    for i in range(f0.size):
        work[i] = (f1[i] - f0[i]) / scale[i]
    d2 = _rms(work) / h0
    if d1 <= 1e-15 and d2 <= 1e-15:
        h1 = max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** (1.0 / 8.0)
    return min(100.0 * h0, h1) if math.isfinite(h1) else 100.0 * h0


@numba.njit(cache=True, inline="always")
def _stage(y: Array, k: Array, h: float, j: int, out: Array) -> None:
    """The state at stage ``j`` of a step of size ``h`` from ``y``: ``y + h sum_m A[j, m] k[m]``."""
    for i in range(y.size):
        acc = 0.0
        for m in range(j):
            acc += _A[j, m] * k[m, i]
        out[i] = y[i] + h * acc


@numba.njit(cache=True, inline="always")
def _solution(y: Array, k: Array, h: float, out: Array) -> None:
    """The eighth-order solution at the step's end: ``y + h sum_m B[m] k[m]``."""
    for i in range(y.size):
        acc = 0.0
        for m in range(_STAGES):
            acc += _B[m] * k[m, i]
        out[i] = y[i] + h * acc


@numba.njit(cache=True, inline="always")
def _error_norm(y: Array, y_new: Array, k: Array, h: float, rtol: float, atol: float) -> float:
    """scipy's ``DOP853._estimate_error_norm`` of the step from ``y`` to ``y_new``."""
    e5, e3 = 0.0, 0.0
    for i in range(y.size):
        size = atol + max(abs(y[i]), abs(y_new[i])) * rtol
        a3, a5 = 0.0, 0.0
        for m in range(_STAGES + 1):
            a3 += _E3[m] * k[m, i]
            a5 += _E5[m] * k[m, i]
        e3 += (a3 / size) ** 2
        e5 += (a5 / size) ** 2
    return 0.0 if e5 == 0.0 and e3 == 0.0 else h * e5 / math.sqrt((e5 + 0.01 * e3) * y.size)


@numba.njit(cache=True, inline="always")
def _largest(y: Array, lo: int) -> float:
    """``max_i |y_i|`` over ``i >= lo``, as a loop.

    A loop, because numba's array reductions (``np.max``) live in ``numba.np.arraymath``, whose
    import (through its BLAS check, ``scipy.linalg``) a cached load of this module would then pay.
    """
    largest = 0.0
    for i in range(lo, y.size):
        largest = max(largest, abs(y[i]))
    return largest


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
    max_evaluations: int,
    max_state: float,
) -> tuple[int, Array, Array, int, int]:
    """Integrate ``y = [t, u, qdot, theta_hat]`` from ``y0`` until ``t = horizon``.

    Returns ``(status, t, y, accepted, evaluations)``: every accepted state (``y`` without its
    ``t``, in the gap coordinates) and its time. The status is ``COMPLETED``,
    ``STEP_UNDERFLOW`` (the step fell below ten spacings of ``s``, scipy's "required step
    size is less than spacing between numbers"), ``RESOLUTION_REACHED`` (the same, where the
    step last refused had a stage closer to the barrier than the field can be evaluated),
    ``DIVERGED`` (a component of the state past
    ``max_state`` or the field undefined at the start) or ``BUDGET_EXHAUSTED`` (more than
    ``max_evaluations`` evaluations of the field).
    """
    # One piece: the compiled step loop of scipy's DOP853 (initial step, stages, error norm,
    # step control, buffer growth) keeps its state in locals; the loop's parts are named below.
    if int(params[MUTATION_SLOT]) == SHORT_RECHECK:
        # A planted defect (verification.fastpath._mutants).
        horizon = min(horizon, SHORT_RECHECK_END)
    n = y0.size
    capacity = 1024
    ts = np.empty(capacity)
    ys = np.empty((capacity, n - 1))
    ts[0] = y0[0]
    ys[0] = y0[1:]
    count = 1
    k = np.empty((_STAGES + 1, n))
    y = y0.copy()
    y_new = np.empty(n)
    stage = np.empty(n)
    scale = np.empty(n)
    err5 = np.empty(n)
    evaluations = 1
    if _field(y, params, reference, kind, constraint, k[0]) != OK:
        return DIVERGED, ts[:1], ys[:1], 0, evaluations

    # select_initial_step, over an unbounded interval of s.
    h0, d1 = _first_step(y, k[0], rtol, atol, scale, stage)
    for i in range(n):
        stage[i] = y[i] + h0 * k[0, i]
    _field(stage, params, reference, kind, constraint, k[1])
    evaluations += 1
    h = _initial_step(h0, d1, k[0], k[1], scale, err5)

    s = 0.0
    accepted = 0
    rejected = False
    status = COMPLETED
    unresolved = False  # whether the last step was refused for a stage beyond the resolution
    while y[0] < horizon:
        if evaluations > max_evaluations:
            status = BUDGET_EXHAUSTED
            break
        if h < 10.0 * max(abs(s), 1.0) * 2.220446049250313e-16:
            status = RESOLUTION_REACHED if unresolved else STEP_UNDERFLOW
            break
        unresolved = False
        for j in range(1, _STAGES):
            _stage(y, k, h, j, stage)
            if _field(stage, params, reference, kind, constraint, k[j]) == _UNRESOLVED:
                unresolved = True
        _solution(y, k, h, y_new)
        if _field(y_new, params, reference, kind, constraint, k[_STAGES]) == _UNRESOLVED:
            unresolved = True
        evaluations += _STAGES
        norm = _error_norm(y, y_new, k, h, rtol, atol)
        if not norm < 1.0:
            h *= max(_MIN_FACTOR, _SAFETY * norm**_EXPONENT) if math.isfinite(norm) else _MIN_FACTOR
            rejected = True
            continue
        if y_new[0] - horizon > 1e-12 * max(1.0, horizon):
            # Aim at the horizon: t is nearly linear in s over one step.
            h *= min(0.999, max(0.1, (horizon - y[0]) / (y_new[0] - y[0])))
            rejected = True
            continue
        factor = _MAX_FACTOR if norm == 0.0 else min(_MAX_FACTOR, _SAFETY * norm**_EXPONENT)
        if rejected:
            factor = min(1.0, factor)
        rejected = False
        s += h
        h *= factor
        y[:] = y_new
        y[0] = min(y[0], horizon)
        k[0] = k[_STAGES]
        accepted += 1
        if count == capacity:
            capacity *= 2
            grown_t = np.empty(capacity)
            grown_y = np.empty((capacity, n - 1))
            grown_t[:count] = ts[:count]
            grown_y[:count] = ys[:count]
            ts, ys = grown_t, grown_y
        ts[count] = y[0]
        ys[count] = y[1:]
        count += 1
        if _largest(y, 1) > max_state:
            status = DIVERGED
            break
    return status, ts[:count], ys[:count], accepted, evaluations


#: :func:`keeps_region`'s answer where the field has a kink at ``z_i = 0`` (it does not step such a
#: field; the 5(4) pair of :func:`verification.fastpath._kernel.integrate` cuts its steps there).
NOT_SMOOTH = -1
#: Points of the interpolant between two accepted steps at which :func:`keeps_region` judges
#: the region.
BETWEEN = 3


@numba.njit(cache=True)
def hermite5(
    q0: float, d0: float, a0: float, q1: float, d1: float, a1: float, h: float, theta: float
) -> float:
    """The quintic Hermite interpolant at ``theta`` in ``[0, 1]`` of a step of length ``h``.

    The step's ends have the values ``q0``, ``q1``, first derivatives ``d0``, ``d1`` and second
    derivatives ``a0``, ``a1``. The interpolant is exact for polynomials of degree 5, and for a
    smooth ``q`` in error at most ``h^6 max|q^(6)| / 46080`` (``max theta^3 (1 - theta)^3 / 6! =
    1 / (64 6!)``).
    """
    t2 = theta * theta
    t3 = t2 * theta
    t4 = t3 * theta
    t5 = t4 * theta
    h00 = 1.0 - 10.0 * t3 + 15.0 * t4 - 6.0 * t5
    h10 = theta - 6.0 * t3 + 8.0 * t4 - 3.0 * t5
    h20 = 0.5 * t2 - 1.5 * t3 + 1.5 * t4 - 0.5 * t5
    h21 = 0.5 * t3 - t4 + 0.5 * t5
    h11 = -4.0 * t3 + 7.0 * t4 - 3.0 * t5
    h01 = 10.0 * t3 - 15.0 * t4 + 6.0 * t5
    return h00 * q0 + h * (h10 * d0 + h11 * d1) + h * h * (h20 * a0 + h21 * a1) + h01 * q1


@numba.njit(cache=True)
def _inside_between(
    t: float,
    h: float,
    y: Array,
    f0: Array,
    y_new: Array,
    f1: Array,
    params: Array,
    reference: Array,
    kind: int,
    constraint: Array,
    between: int,
    row_t: Array,
    row_y: Array,
) -> bool:
    """Whether ``|x_i| < kc_i`` at ``between`` evenly spaced points inside a step.

    The step is from ``(t, y)`` to ``(t + h, y_new)``; ``q`` there is from :func:`hermite5`
    (``qdot`` and ``qddot`` at both ends are the fields ``f0``, ``f1``). ``row_t`` (1) and
    ``row_y`` (1 x n) are the caller's room for each point, which :func:`inside_region_along`
    reads (``q`` only).
    """
    for j in range(1, between + 1):
        theta = j / (between + 1.0)
        for i in range(2):
            row_y[0, i] = hermite5(y[i], f0[i], f0[i + 2], y_new[i], f1[i], f1[i + 2], h, theta)
        row_t[0] = t + theta * h
        if not inside_region_along(row_t, row_y, params, reference, kind, constraint):
            return False
    return True


@numba.njit(cache=True)
def keeps_region(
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
    between: int,
) -> tuple[int, int, int, int, Array]:
    """Whether the run from the joint state ``y0`` keeps ``|x_i| < kc_i`` until ``horizon``.

    This is a feasible-set map's question, on a field without a kink (constant limits ``k_a =
    k_b``, and no torque limit: :func:`~verification.fastpath._kernel.analytic_field`).

    DOP853's 8(5,3) pair with :func:`integrate`'s error norm and step control, in the joint
    coordinates ``[q, qdot, theta_hat]`` against ``t``, at the same tolerances as the fast path.
    The region is judged at the start, at every accepted step and at ``between`` points inside
    each (:func:`_inside_between`): the pair's steps are too far apart on the constant
    barrier's ringing to see its peaks, and with ``between = 3`` it judges about as many points
    a period as the 5(4) pair takes steps (docs/explanation/accuracy.md).

    Returns ``(status, accepted, rejected, evaluations, y)``, ``y`` the last state accepted
    (at ``horizon`` if the run completed). The status answers the question:
    ``COMPLETED`` (kept) or ``LEFT_REGION`` (not kept, ended at the first point outside). Any
    other leaves it to :func:`verification.fastpath._kernel.integrate`: :data:`NOT_SMOOTH` (the
    field has a kink), ``BARRIER_REACHED`` (a stage left the barrier's domain: the run is within a
    step of the barrier, which the gap coordinates follow), ``DIVERGED`` (the state past
    ``max_state``, or not finite at the start), ``STEP_UNDERFLOW``, ``BUDGET_EXHAUSTED``
    (``max_steps`` trial steps).
    """
    # One piece, as :func:`integrate`: a compiled step loop whose state lives in its locals.
    if not analytic_field(params):
        return NOT_SMOOTH, 0, 0, 0, y0.copy()
    n = y0.size
    k = np.empty((_STAGES + 1, n))
    y = y0.copy()
    y_new = np.empty(n)
    stage = np.empty(n)
    scale = np.empty(n)
    err5 = np.empty(n)
    row_t, row_y = np.empty(1), np.empty((1, n))  # a point inside a step
    evaluations = 1
    if rhs(0.0, y, params, reference, kind, constraint, k[0]) != OK:
        return DIVERGED, 0, 0, evaluations, y
    start_t, start_y = np.zeros(1), y0.reshape((1, n))
    if not inside_region_along(start_t, start_y, params, reference, kind, constraint):
        return LEFT_REGION, 0, 0, evaluations, y

    # select_initial_step, as :func:`integrate` above (scipy's).
    h0, d1 = _first_step(y, k[0], rtol, atol, scale, stage)
    h0 = min(h0, horizon)
    for i in range(n):
        stage[i] = y[i] + h0 * k[0, i]
    if rhs(h0, stage, params, reference, kind, constraint, k[1]) != OK:
        return BARRIER_REACHED, 0, 0, evaluations + 1, y
    evaluations += 1
    h = _initial_step(h0, d1, k[0], k[1], scale, err5)

    t = 0.0
    accepted, rejected = 0, 0
    after_rejection = False
    while t < horizon:
        if accepted + rejected >= max_steps:
            return BUDGET_EXHAUSTED, accepted, rejected, evaluations, y
        if h < 10.0 * max(abs(t), 1.0) * 2.220446049250313e-16:
            return STEP_UNDERFLOW, accepted, rejected, evaluations, y
        last = h >= horizon - t
        if last:
            h = horizon - t
        for j in range(1, _STAGES):
            _stage(y, k, h, j, stage)
            evaluations += 1
            if rhs(t + _C[j] * h, stage, params, reference, kind, constraint, k[j]) != OK:
                return BARRIER_REACHED, accepted, rejected, evaluations, y
        _solution(y, k, h, y_new)
        evaluations += 1
        if rhs(t + h, y_new, params, reference, kind, constraint, k[_STAGES]) != OK:
            return BARRIER_REACHED, accepted, rejected, evaluations, y
        norm = _error_norm(y, y_new, k, h, rtol, atol)
        if not norm < 1.0:
            h *= max(_MIN_FACTOR, _SAFETY * norm**_EXPONENT) if math.isfinite(norm) else _MIN_FACTOR
            rejected += 1
            after_rejection = True
            continue
        if not _largest(y_new, 0) <= max_state:
            return DIVERGED, accepted + 1, rejected, evaluations, y_new
        if not _inside_between(
            t, h, y, k[0], y_new, k[_STAGES], params, reference, kind, constraint, between,
            row_t, row_y,
        ):  # fmt: skip
            return LEFT_REGION, accepted + 1, rejected, evaluations, y_new
        t_new = horizon if last else t + h
        start_t[0] = t_new
        if not inside_region_along(
            start_t, y_new.reshape((1, n)), params, reference, kind, constraint
        ):
            return LEFT_REGION, accepted + 1, rejected, evaluations, y_new
        factor = _MAX_FACTOR if norm == 0.0 else min(_MAX_FACTOR, _SAFETY * norm**_EXPONENT)
        if after_rejection:
            factor = min(1.0, factor)
        after_rejection = False
        t = t_new
        y[:] = y_new
        k[0] = k[_STAGES]
        accepted += 1
        h *= factor
    return COMPLETED, accepted, rejected, evaluations, y
