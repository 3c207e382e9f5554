"""Interval branch-and-bound: every box of a region proved, or split down to a minimum width.

:func:`bisect` examines boxes depth first. A box the examination proves is done; one it does
not is halved along its widest side, until the widest side is at most the minimum width. A
counter-point certified in a box that cannot be proved at the minimum width refutes the claim
and ends the search; without one the search goes on through the other boxes (one of them may
hold a counter-point), and the claim is not proved, stuck on the first such box.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from verification.proofs._balls import Undecided
from verification.proofs._result import NOT_PROVED, PROVED, REFUTED, CounterPoint, ProofStatus

Array = NDArray[np.float64]

#: The most boxes one search examines before it gives up (not proved, the budget named).
MAX_BOXES = 200_000

#: What an examination may raise on a box it cannot decide: an undecided comparison, an
#: operation outside its domain, or a function that does not take balls.
EVALUATION_ERRORS = (Undecided, ArithmeticError, ValueError, TypeError)


@dataclass(frozen=True)
class Examined:
    """What examining one box showed: proved or not, a bound proved on it, why not.

    ``refine`` marks a box proved whose bound is still loose: it is split while it is wider
    than the minimum width, and counts as proved at it.
    """

    proved: bool
    bound: float | None = None
    reason: str = ""
    refine: bool = False


@dataclass(frozen=True)
class Bisection:
    """The outcome of :func:`bisect`."""

    status: ProofStatus
    boxes: int
    #: The least of the bounds the proved boxes gave (``None`` if they gave none).
    bound: float | None
    #: ``(n, 2)`` low and high of the box where the search stuck or was refuted.
    box: Array | None
    counterpoint: CounterPoint | None
    reason: str


def bisect(
    boxes: Iterable[Array],
    examine: Callable[[Array], Examined],
    refute: Callable[[Array], CounterPoint | None],
    min_width: float,
    relative: bool = False,
    max_boxes: int = MAX_BOXES,
) -> Bisection:
    """Prove a claim on every box of ``boxes`` (each ``(n, 2)``: low and high per variable).

    Parameters
    ----------
    examine
        Decides one box; an :data:`EVALUATION_ERRORS` it raises counts as not proved.
    refute
        Looks for a certified counter-point in a box that cannot be proved at the minimum
        width.
    min_width
        A box whose widest side is at most this is not split further.
    relative
        Widths in units of the widths of the initial box a box came from (for partitions
        whose boxes shrink toward a singular end), instead of the variables' own units.
    max_boxes
        The budget of examinations.
    """
    stack: list[tuple[Array, Array]] = []
    stuck: tuple[Array, str] | None = None
    for box in reversed(list(boxes)):
        box = np.asarray(box, dtype=float)
        scale = box[:, 1] - box[:, 0] if relative else np.ones(len(box))
        stack.append((box, np.where(scale > 0, scale, 1.0)))
    examined, bound = 0, None
    while stack:
        box, scale = stack.pop()
        examined += 1
        if examined > max_boxes:
            return Bisection(
                NOT_PROVED,
                examined - 1,
                bound,
                box,
                None,
                f"the budget of {max_boxes} boxes ran out",
            )
        try:
            outcome = examine(box)
        except EVALUATION_ERRORS as error:
            outcome = Examined(False, reason=f"{type(error).__name__}: {error}")
        widths = (box[:, 1] - box[:, 0]) / scale
        axis = int(np.argmax(widths))
        low, high = box[axis]
        middle = low + (high - low) / 2
        smallest = widths[axis] <= min_width or not low < middle < high
        if outcome.proved and (smallest or not outcome.refine):
            if outcome.bound is not None:
                bound = outcome.bound if bound is None else min(bound, outcome.bound)
            continue
        if smallest:
            found = refute(box)
            if found is not None:
                return Bisection(REFUTED, examined, bound, box, found, outcome.reason)
            # Not proved; the boxes left may still hold a certified counter-point.
            stuck = stuck or (box, outcome.reason)
            continue
        upper, lower = box.copy(), box.copy()
        lower[axis, 1] = middle
        upper[axis, 0] = middle
        stack.append((upper, scale))
        stack.append((lower, scale))
    if stuck is not None:
        return Bisection(NOT_PROVED, examined, bound, stuck[0], None, stuck[1])
    return Bisection(PROVED, examined, bound, None, None, "")
