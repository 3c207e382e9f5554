"""``controller/``'s closed loop in ball arithmetic, at states the joint angles cannot hold.

Next to the barrier double precision cannot compare the two implementations: the kernel
follows such a state in the gap coordinates ``u`` (:func:`verification.fastpath._kernel.evaluate`),
which ``q`` cannot hold. This module evaluates ``controller/``'s own field,
:func:`controller.vector_field` unchanged, on python-flint's ``arb`` balls at a precision that
holds the state: ``x = xd + c + h tanh(u)`` is formed in balls from ``controller/``'s doubles
(``c``, ``h`` from its own limits at ``t``), ``q`` from it by the inverse kinematics on the
scenario's elbow branch. Precision:
``2 |u| log2(e)`` bits plus :data:`GUARD_BITS`; states deeper than :data:`MAX_BITS` allow are
not evaluated (``None``).

Derivation: docs/explanation/rechecks.md.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from controller import Scenario, vector_field
from controller.designs import design_of

Array = NDArray[np.float64]

#: Bits beyond those the gap itself needs: the field's own cancellations (z = x - xd, the
#: regressor's sums) cost at most a few dozen.
GUARD_BITS = 192
#: The most bits a state is evaluated with (a gap down to about e^-5400).
MAX_BITS = 16_000


def bits_for(u: Array) -> int | None:
    """The precision that holds a state with gap coordinates ``u``.

    ``None`` past :data:`MAX_BITS`.
    """
    needed = math.ceil(2.0 * float(np.max(np.abs(u))) * math.log2(math.e)) + GUARD_BITS
    return needed if needed <= MAX_BITS else None


def rescaled_field(scenario: Scenario, t: float, y: Array) -> tuple[Array, Array] | None:
    """``controller/``'s field against the rescaled time.

    At ``y = [u, qdot, theta_hat]`` and ``t``, the field is ``sigma [qddot, theta_hat_dot]`` with
    ``sigma = sech^2(u_1) sech^2(u_2)`` (the kernel's components 2 to 5 in
    :data:`verification.fastpath.GAP`), as ``(midpoints, radii)``; ``None`` where the state is
    deeper than :data:`MAX_BITS` hold or ``controller/`` leaves its domain there.
    """
    import flint

    bits = bits_for(y[0:2])
    if bits is None:
        return None
    before = flint.ctx.prec
    flint.ctx.prec = bits
    try:
        return _rescaled_field(scenario, t, y, flint.arb)
    finally:
        flint.ctx.prec = before


def _rescaled_field(scenario: Scenario, t: float, y: Array, arb: Any) -> tuple[Array, Array] | None:
    reference, constraint = scenario.signals_at(np.asarray(t, dtype=float))
    limits = design_of(scenario).limits(scenario, constraint, reference)
    robot = scenario.robot
    u = [arb(float(v)) for v in y[0:2]]
    tanh = [v.tanh() for v in u]
    x = []
    for i in range(2):
        ka, kb = arb(float(limits.k_a[i])), arb(float(limits.k_b[i]))
        x.append(arb(float(reference.xd[i])) + (kb - ka) / 2 + (ka + kb) / 2 * tanh[i])
    r1, r2 = x[0] - arb(robot.base[0]), x[1] - arb(robot.base[1])
    l1, l2 = arb(robot.l1), arb(robot.l2)
    c2 = (r1 * r1 + r2 * r2 - l1 * l1 - l2 * l2) / (2 * l1 * l2)
    if not abs(c2) < 1:
        return None
    q2 = scenario.elbow * c2.acos()
    q1 = arb.atan2(r2, r1) - arb.atan2(l2 * q2.sin(), l1 + l2 * q2.cos())
    state = np.array([q1, q2, *(arb(float(v)) for v in y[2:6])], dtype=object)
    with np.errstate(all="ignore"):
        field = vector_field(scenario, np.asarray(t, dtype=float), state)
    sigma = (1 / (u[0].cosh() ** 2)) * (1 / (u[1].cosh() ** 2))
    scaled = [sigma * field[i] for i in range(2, 6)]
    if not all(isinstance(v, arb) and v.is_finite() for v in scaled):  # outside the domain
        return None
    return (
        np.array([float(v.mid()) for v in scaled]),
        np.array([float(v.rad()) for v in scaled]),
    )
