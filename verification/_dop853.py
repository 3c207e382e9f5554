"""DOP853 on the gap coordinates, compiled: the integrator of the barrier re-check.

The method is scipy's ``DOP853`` (the explicit 8(5,3) pair of Dormand and Prince, Hairer,
Norsett & Wanner II.10), with scipy's coefficients (:mod:`verification._dop853_tableau`), its
error norm (``DOP853._estimate_error_norm``) and its step-size control
(``RungeKutta._step_impl``, ``select_initial_step``) as scipy has them, stepped over the
rescaled field of :func:`verification._kernel.rescaled`. Compiled, because a re-check through a
run of repeated bounces takes tens of thousands of steps, which cost ~0.3 ms each through
scipy's Python loop (10 s for one run) and ~10 us here. ``tests/verification`` checks it against
scipy's own ``DOP853`` on the same field.

Against the rescaled time ``s`` the run ends where ``t`` (the first component) reaches the
horizon: a step whose ``t`` would pass it by more than ``1e-12`` of it is cut by the ratio of
the remaining time to the step's (``t`` is nearly linear in ``s`` over one step) and tried again.
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numpy.typing import NDArray

from verification import _dop853_tableau as _coefficients
from verification._kernel import (
    _OK,
    BUDGET_EXHAUSTED,
    COMPLETED,
    DIVERGED,
    STEP_UNDERFLOW,
    rescaled,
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
) -> bool:
    """The rescaled field into ``out``; ``nan`` (which any error norm rejects) where undefined."""
    if rescaled(y, params, reference, kind, constraint, out) != _OK:
        out[:] = np.nan
        return False
    return True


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
    size is less than spacing between numbers"), ``DIVERGED`` (a component of the state past
    ``max_state`` or the field undefined at the start) or ``BUDGET_EXHAUSTED`` (more than
    ``max_evaluations`` evaluations of the field).
    """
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
    if not _field(y, params, reference, kind, constraint, k[0]):
        return DIVERGED, ts[:1], ys[:1], 0, evaluations

    # select_initial_step, over an unbounded interval of s.
    for i in range(n):
        scale[i] = atol + abs(y[i]) * rtol
        stage[i] = y[i] / scale[i]
    d0 = _rms(stage)
    for i in range(n):
        stage[i] = k[0, i] / scale[i]
    d1 = _rms(stage)
    h0 = 1e-6 if d0 < 1e-5 or d1 < 1e-5 else 0.01 * d0 / d1
    for i in range(n):
        stage[i] = y[i] + h0 * k[0, i]
    _field(stage, params, reference, kind, constraint, k[1])
    evaluations += 1
    for i in range(n):
        err5[i] = (k[1, i] - k[0, i]) / scale[i]
    d2 = _rms(err5) / h0
    if d1 <= 1e-15 and d2 <= 1e-15:
        h1 = max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** (1.0 / 8.0)
    h = min(100.0 * h0, h1) if math.isfinite(h1) else 100.0 * h0

    s = 0.0
    accepted = 0
    rejected = False
    status = COMPLETED
    while y[0] < horizon:
        if evaluations > max_evaluations:
            status = BUDGET_EXHAUSTED
            break
        if h < 10.0 * max(abs(s), 1.0) * 2.220446049250313e-16:
            status = STEP_UNDERFLOW
            break
        for j in range(1, _STAGES):
            for i in range(n):
                acc = 0.0
                for m in range(j):
                    acc += _A[j, m] * k[m, i]
                stage[i] = y[i] + h * acc
            _field(stage, params, reference, kind, constraint, k[j])
        for i in range(n):
            acc = 0.0
            for m in range(_STAGES):
                acc += _B[m] * k[m, i]
            y_new[i] = y[i] + h * acc
        _field(y_new, params, reference, kind, constraint, k[_STAGES])
        evaluations += _STAGES
        e5, e3 = 0.0, 0.0
        for i in range(n):
            scale = atol + max(abs(y[i]), abs(y_new[i])) * rtol
            a3, a5 = 0.0, 0.0
            for m in range(_STAGES + 1):
                a3 += _E3[m] * k[m, i]
                a5 += _E5[m] * k[m, i]
            e3 += (a3 / scale) ** 2
            e5 += (a5 / scale) ** 2
        norm = 0.0 if e5 == 0.0 and e3 == 0.0 else h * e5 / math.sqrt((e5 + 0.01 * e3) * n)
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
        if np.max(np.abs(y[1:])) > max_state:
            status = DIVERGED
            break
    return status, ts[:count], ys[:count], accepted, evaluations
