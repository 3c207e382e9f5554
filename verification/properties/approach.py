"""Does a run that stopped at the barrier reach it? The approach decided by the field itself.

A run in the gap coordinates that stops at the barrier ends at its closest resolved approach:
the distance ``d*`` to the barrier it is nearest (``k_b - z`` or ``k_a + z``, exact however
small) and the speed ``w = -d_dot > 0`` at which it closes. :func:`decide` reads the closed
loop's physical field at :data:`OFFSETS` further depths
(:func:`verification.fastpath._kernel.approach_profile`), bounds the work ``W`` the field can
do against the approach over the rest of the way (:func:`_log_integral`), and calls it a
crossing (``reaches``) when ``W <= eps w^2 / 4`` (:data:`SPEED_SHARE`) and no other component
of the state moves by half a unit in its last place on the way. The theorem under test is not
used; a log barrier's push back does unbounded work and decides nothing. An approach that
fails says which condition failed. Everything is done in logarithms, since ``d*`` may be
``e^-2e6``.

Derivation: docs/explanation/gap-coordinates.md.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from verification import fastpath
from verification.fastpath import fast_path
from verification.simulation import Trace

Array = NDArray[np.float64]

#: The offsets of ``u`` (toward the barrier) at which the field is evaluated beyond the stop:
#: ``0.5 (e^(j / 10) - 1)`` for ``j = 0 .. 90``, from 0.05 to 4,051.
OFFSETS = 0.5 * np.expm1(0.1 * np.arange(91))
#: The deepest intervals of the profile whose shares of an integral set its tail's ratio.
TAIL_INTERVALS = 5
#: The share of ``w^2`` that the field's work over the rest of the way may take: ``eps / 4``.
SPEED_SHARE = float(np.finfo(float).eps) / 4.0
_COLUMN = {name: i for i, name in enumerate(fastpath.APPROACH_COLUMNS)}


@dataclass(frozen=True)
class Approach:
    """The decision of one stop at the barrier (docs/explanation/gap-coordinates.md).

    ``reaches`` is whether the argument shows the solution reaching the barrier; ``detail``
    gives the figures, or the condition that failed. Logarithms are natural, of SI values.
    """

    axis: int
    log_distance: float
    speed: float
    log_work: float
    log_time: float
    depths: int
    reaches: bool
    detail: str


def _half_ulp_log(value: float) -> float:
    """``log(ulp(value) / 2)``."""
    return math.log(float(np.spacing(abs(value)))) - math.log(2.0)


def _log(value: float) -> float:
    return math.log(value) if value > 0.0 else -math.inf


def _log_integral(log_depth: Array, values: Array) -> float:
    """``log`` of an upper bound of ``int_0^d0 max(0, v) dd`` from samples ``values``.

    The samples are at the decreasing depths ``d_j = e^log_depth[j]`` (their finite prefix); the
    result is ``inf`` where there is no finite one.

    Each interval ``[d_(j+1), d_j]`` counts at the larger of its end values (the field has no
    spike narrower than the grid); below the deepest sample the intervals' shares go on as a
    geometric series at the largest ratio of the last :data:`TAIL_INTERVALS`, which must be
    below 1: a bounded integrand's shares shrink with the interval's width, an integrable
    singularity's (``d^-p``, ``p < 1``) like ``d^(1-p)``, while one as steep as ``1 / d`` (a
    log barrier's push back) keeps them from shrinking, and has no finite bound.
    """
    finite = np.isfinite(values) & np.isfinite(log_depth)
    count = int(np.argmin(finite)) if not finite.all() else finite.size
    if count < TAIL_INTERVALS + 2:
        return math.inf
    depth, value = log_depth[:count], np.maximum(values[:count], 0.0)
    with np.errstate(divide="ignore"):
        log_width = depth[:-1] + np.log(-np.expm1(depth[1:] - depth[:-1]))
        shares = log_width + np.log(np.maximum(value[:-1], value[1:]))
        last = shares[-TAIL_INTERVALS - 1 :]
        # a share that stays zero keeps the ratio zero (-inf - -inf would be nan)
        steps = np.where((last[1:] == -np.inf), -np.inf, np.diff(last))
    if np.all(shares == -np.inf):
        return -math.inf
    total = float(np.logaddexp.reduce(shares))
    steepest = float(np.max(np.where(np.isnan(steps), math.inf, steps)))
    if steepest == -math.inf:  # the shares vanished: the integrand is zero there
        return total
    if not steepest < 0.0:
        return math.inf
    tail = float(shares[-1]) + steepest - math.log(-math.expm1(steepest))
    return float(np.logaddexp(total, tail))


def decide(trace: Trace) -> Approach | None:
    """The approach of a run whose last accepted state is in the gap coordinates.

    It is decided by the field (the module docstring); ``None`` for a run whose last state is not.
    """
    u = np.asarray(trace.u)
    if not len(u) or not np.all(np.isfinite(u[-1])):
        return None
    scenario = trace.scenario
    axis = int(np.argmin(trace.gap[-1]))
    t = float(trace.t[-1])
    y = np.concatenate((u[-1], trace.qdot[-1], trace.theta_hat[-1]))
    out = np.empty((OFFSETS.size, len(_COLUMN)))
    filled = fast_path(scenario).approach_profile(t, y, axis, OFFSETS, out)
    profile = out[:filled]

    def decided(reaches: bool, log_work: float, log_time: float, why: str) -> Approach:
        return Approach(axis, log_d, speed, log_work, log_time, filled, reaches, why)

    log_d = float(profile[0, _COLUMN["log_d"]]) if filled else math.nan
    speed = -float(profile[0, _COLUMN["d_dot"]]) if filled else math.nan
    where = f"axis {axis + 1}, distance e^{log_d:.6g} m"
    if not filled:
        return decided(False, math.nan, math.nan, f"{where}: the field is undefined at the stop")
    if not speed > 0.0:
        return decided(
            False, math.nan, math.nan, f"{where}: not closing at the stop (d_dot = {-speed:.3g})"
        )
    log_depth = profile[:, _COLUMN["log_d"]]
    log_work = _log_integral(log_depth, profile[:, _COLUMN["d_ddot"]])
    log_speed = math.log(speed)
    # The closing speed stays above w sqrt(1 - eps / 2) > w (1 - eps): the rest of the way
    # lasts at most d* / (w (1 - eps)), and a rate's integral over it in time is at most its
    # integral over the distance divided by that speed.
    log_slowest = log_speed + math.log1p(-2.0 * SPEED_SHARE)
    log_time = log_d - log_slowest
    if not math.isfinite(log_work):
        return decided(
            False,
            math.inf,
            log_time,
            f"{where}, closing at {speed:.4g} m/s: the field's push back over the {filled} "
            "depths it was evaluated at grows toward the barrier as fast as 1 / d or faster "
            "(or passes the double range first): no finite bound on its work over the rest "
            "of the way",
        )
    figures = (
        f"{where}, closing at {speed:.4g} m/s; over the rest of the way the field's push back "
        f"(at {filled} depths, down to e^{float(log_depth[-1]):.6g} m) does at most "
        f"e^{log_work:.6g} m^2/s^2 of work against w^2 = {speed * speed:.4g}"
    )
    if not log_work <= math.log(SPEED_SHARE) + 2.0 * log_speed:
        return decided(False, log_work, log_time, f"{figures}, more than eps w^2 / 4")
    moves: dict[str, tuple[Any, float]] = {
        "t": (t, log_time),
        "qdot": (trace.qdot[-1], _log_integral(log_depth, profile[:, _COLUMN["qddot"]])),
        "theta_hat": (
            trace.theta_hat[-1],
            _log_integral(log_depth, profile[:, _COLUMN["theta_hat_dot"]]),
        ),
        "u of the other axis": (
            u[-1, 1 - axis],
            _log_integral(log_depth, profile[:, _COLUMN["u_other_dot"]]),
        ),
    }
    for name, (values, log_integral) in moves.items():
        log_move = log_integral if name == "t" else log_integral - log_slowest
        smallest = float(np.min(np.maximum(np.abs(np.atleast_1d(values)), 1.0)))
        if not log_move <= _half_ulp_log(smallest):
            return decided(
                False,
                log_work,
                log_time,
                f"{figures}; but {name} may move by e^{log_move:.6g} over it, more than half "
                "its last place",
            )
    return decided(
        True,
        log_work,
        log_time,
        f"{figures}: the barrier is reached within e^{log_time:.6g} s, over which no other "
        "component of the state moves by half its last place",
    )
