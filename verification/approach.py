"""Does a run that stopped at the barrier reach it? The approach decided by the field itself.

A run in the gap coordinates that stops at the barrier (it came closer than its coordinates
resolve, or every smaller step left the domain) ends at its closest resolved approach: the
distance ``d*`` to the barrier it is nearest (``k_b - z`` or ``k_a + z``, exact however small)
and the speed ``w = -d_dot > 0`` at which it closes. Whether the solution from there reaches
the barrier is a question about the field, answered here without the theorem under test.

*The argument.* While ``d > 0`` and ``d_dot < 0``, ``d(d_dot^2 / 2) / dd = d_ddot``, so if
``d_ddot <= A`` on the rest of the way, ``d_dot^2 / 2 >= w^2 / 2 - A d*`` all along it. With
``A d* < w^2 / 2`` the speed never falls to zero and the barrier is reached within ``T <= d* /
sqrt(w^2 - 2 A d*)``: a crossing in finite time, whatever the design or the controller, however
large the force is, provided it is bounded where the run has not been.

*The bound ``A`` comes from the field.* :func:`verification._kernel.approach_profile`
evaluates the closed loop's physical field (against ``t``, unscaled) at the stop state with its
depth moved further toward the barrier, at :data:`OFFSETS` of the gap coordinate ``u``
(``d ~ e^-2u``): from a twentieth of ``u`` near the stop, each a tenth further than the last,
to 4,000, a depth of ``d* e^-8000``. ``A`` is the largest ``max(0, d_ddot)`` over them, which
bounds ``d_ddot`` between them and below the deepest on the assumption that the field has no
spike narrower than a tenth of the depth. A profile that stops being finite (a log barrier's
coupling grows like ``1 / d`` and passes the double range) or cannot be evaluated (a plug-in's
shape takes ``1 - |xi|`` as a double, which underflows) gives no bound, and nothing is decided.

*Why the state may be frozen at the stop.* ``A`` is read at the stop state's velocities,
estimates and time, so the argument needs them unchanged on the rest of the way. It lasts at
most ``T``; over it every other component ``y_k`` moves by at most ``T max|y_k_dot|`` (the
largest rate over the profile). The approach is decided only where that is below half a unit
in the last place of ``max(|y_k|, 1)`` for every ``k`` (``t`` included; the field is smooth in
each on a scale of one unit or more, so it moves less than a rounding of ``y_k`` would move
it): to double precision the rest of the way is then the profile's states. The closing speed
itself changes: requiring ``A d* <= eps w^2 / 4`` (:data:`SPEED_SHARE`), not just ``< w^2 /
2``, keeps ``d_dot`` within a quarter of its own rounding of ``w``, so that it too is frozen,
and leaves ``A`` room to be wrong by a factor of ``2 / eps`` (its rounding is ~1e-12 of it,
:func:`verification._kernel.field_rounding`).
Everything is done in logarithms, since ``d*`` may be ``e^-2e6``.

An approach that passes these is ``reaches``; one that fails says which condition failed, and
the stop is decided otherwise (a finite-time blow-up of the energy) or stays ``unresolvable``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from verification import _kernel
from verification._generated import kernel_of
from verification.simulation import Trace

Array = NDArray[np.float64]

#: The offsets of ``u`` (toward the barrier) at which the field is evaluated beyond the stop:
#: ``0.5 (e^(j / 10) - 1)`` for ``j = 0 .. 90``, from 0.05 to 4,051.
OFFSETS = 0.5 * np.expm1(0.1 * np.arange(91))
#: The share of ``w^2`` that the field's work over the rest of the way may take: ``eps / 4``.
SPEED_SHARE = float(np.finfo(float).eps) / 4.0
_COLUMN = {name: i for i, name in enumerate(_kernel.APPROACH_COLUMNS)}


@dataclass(frozen=True)
class Approach:
    """The decision of one stop at the barrier (see the module docstring).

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


def decide(trace: Trace) -> Approach | None:
    """The approach of a run whose last accepted state is in the gap coordinates, decided by
    the field (module docstring); ``None`` for a run whose last state is not."""
    u = np.asarray(trace.u)
    if not len(u) or not np.all(np.isfinite(u[-1])):
        return None
    scenario = trace.scenario
    axis = int(np.argmin(trace.gap[-1]))
    t = float(trace.t[-1])
    y = np.concatenate((u[-1], trace.qdot[-1], trace.theta_hat[-1]))
    out = np.empty((OFFSETS.size, len(_COLUMN)))
    filled = int(
        kernel_of(scenario).approach_profile(t, y, axis, OFFSETS, *_kernel.pack(scenario), out)
    )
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
    if filled < OFFSETS.size and np.all(np.isfinite(profile[-1])):
        return decided(
            False,
            math.nan,
            math.nan,
            f"{where}: the field cannot be evaluated {OFFSETS[filled]:.3g} deeper in u "
            "(the design's shape takes 1 - |xi| as a double): no bound on the rest of the way",
        )
    pushing_back = np.maximum(profile[:, _COLUMN["d_ddot"]], 0.0)
    if not np.all(np.isfinite(pushing_back)):
        deep = int(np.argmax(~np.isfinite(pushing_back)))
        return decided(
            False,
            math.inf,
            math.nan,
            f"{where}, closing at {speed:.4g} m/s: the field's push back passes the double "
            f"range {OFFSETS[deep]:.3g} deeper in u (it grows without bound toward the "
            "barrier): no bound on the rest of the way",
        )
    log_work = log_d + _log(float(np.max(pushing_back)))
    log_speed = math.log(speed)
    log_time = log_d - log_speed + math.log1p(SPEED_SHARE)
    figures = (
        f"{where}, closing at {speed:.4g} m/s; the field pushes back by at most "
        f"{np.max(pushing_back):.4g} m/s^2 over {filled} depths down to e^-{2 * OFFSETS[-1]:.0f} "
        f"of it: work <= e^{log_work:.6g} m^2/s^2 against w^2 = {speed * speed:.4g}"
    )
    if not log_work <= math.log(SPEED_SHARE) + 2.0 * log_speed:
        return decided(False, log_work, log_time, f"{figures}, more than eps w^2 / 4")
    rates: dict[str, tuple[Any, int]] = {
        "t": (t, -1),
        "qdot": (trace.qdot[-1], _COLUMN["qddot"]),
        "theta_hat": (trace.theta_hat[-1], _COLUMN["theta_hat_dot"]),
        "u of the other axis": (u[-1, 1 - axis], _COLUMN["u_other_dot"]),
    }
    for name, (values, column) in rates.items():
        largest = 1.0 if column < 0 else float(np.max(profile[:, column]))
        smallest = float(np.min(np.maximum(np.abs(np.atleast_1d(values)), 1.0)))
        if not log_time + _log(largest) <= _half_ulp_log(smallest):
            return decided(
                False,
                log_work,
                log_time,
                f"{figures}; but {name} moves by more than half its last place over the rest "
                f"of the way (<= e^{log_time:.6g} s at up to {largest:.3g} per s)",
            )
    return decided(
        True,
        log_work,
        log_time,
        f"{figures}: the barrier is reached within e^{log_time:.6g} s, over which no other "
        "component of the state moves by half its last place",
    )
