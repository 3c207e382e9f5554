"""What a proof returns: the claim, its status on a stated region, and how it was decided."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

ProofStatus = Literal["proved", "refuted", "not proved"]
PROVED: ProofStatus = "proved"
REFUTED: ProofStatus = "refuted"
NOT_PROVED: ProofStatus = "not proved"

#: What each status means, for tables and help texts.
PROOF_STATUSES: dict[ProofStatus, str] = {
    PROVED: "true at every point of the stated region, by exact symbolic identity or by ball "
    "arithmetic over boxes that cover it (outward rounding by the library)",
    REFUTED: "false at a certified counter-point: a ball evaluation there excludes the claim",
    NOT_PROVED: "neither: the method stuck on a box at its minimum width (or the claim is not in "
    "a form it can decide), and no counter-point was certified there",
}


@dataclass(frozen=True)
class Interval:
    """One variable's range: ``low`` to ``high``, each end closed unless said open."""

    name: str
    low: float
    high: float
    open_low: bool = False
    open_high: bool = False

    def __str__(self) -> str:
        # repr: the shortest decimal that reads back as the same double.
        if self.low == self.high and not (self.open_low or self.open_high):
            return f"{self.name} = {self.low!r}"
        left = "(" if self.open_low else "["
        right = ")" if self.open_high else "]"
        return f"{self.name} in {left}{self.low!r}, {self.high!r}{right}"

    @classmethod
    def real_line(cls, name: str) -> Interval:
        """``name`` in ``(-inf, inf)``."""
        return cls(name, -math.inf, math.inf, True, True)


Box = tuple[Interval, ...]


def box_text(box: Box) -> str:
    """``x1 in [a, b], x2 in [c, d]``."""
    return ", ".join(str(i) for i in box)


@dataclass(frozen=True)
class CounterPoint:
    """Where a claim is false, certified: the ball of ``quantity`` there excludes ``claimed``.

    ``where`` is a point (every interval of zero width) or a box for a claim of the mean value
    theorem's kind (some point of the box is a counter-point); ``enclosure`` is Arb's ball.
    """

    where: Box
    quantity: str
    claimed: str
    enclosure: str

    def __str__(self) -> str:
        return f"at {box_text(self.where)}: {self.quantity} = {self.enclosure}, not {self.claimed}"


@dataclass(frozen=True)
class Proof:
    """The outcome of one proof.

    Parameters
    ----------
    claim
        What is claimed, in the paper's notation.
    status
        ``proved``, ``refuted`` (then ``counterpoint`` is set) or ``not proved`` (then
        ``stuck`` holds the box where the method stuck, when it stuck on one).
    region
        The region the claim is about, one interval per variable.
    method
        How it was decided (library and technique).
    boxes
        Boxes examined (1 for an identity).
    min_width
        The width down to which boxes were split (``None`` for an identity); its unit is said
        in ``detail``.
    seconds
        Wall-clock time taken.
    detail
        One sentence: what was shown, or where and why it stopped.
    bound
        A proved bound where the claim has one (the least eigenvalue of ``Mx``, say), as a
        double rounded toward the safe side.
    """

    claim: str
    status: ProofStatus
    region: Box
    method: str
    boxes: int
    min_width: float | None
    seconds: float
    detail: str
    counterpoint: CounterPoint | None = None
    stuck: Box | None = None
    bound: float | None = None

    def __post_init__(self) -> None:
        if (self.status == REFUTED) != (self.counterpoint is not None):
            raise ValueError("a refuted claim, and only one, carries a certified counter-point")
        if self.stuck is not None and self.status != NOT_PROVED:
            raise ValueError("only a claim not proved has a box where the method stuck")

    def __str__(self) -> str:
        text = f"{self.claim}: {self.status} on {box_text(self.region)} ({self.method}; "
        width = "" if self.min_width is None else f", min width {self.min_width:g}"
        text += f"{self.boxes} boxes{width}, {self.seconds:.2f} s): {self.detail}"
        if self.counterpoint is not None:
            text += f"; counter-point {self.counterpoint}"
        if self.stuck is not None:
            text += f"; stuck on {box_text(self.stuck)}"
        return text
