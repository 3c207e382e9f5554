"""Verdicts: what a property says of one trace or one set of sampled states, with its margin.

Every property returns a :class:`Verdict` whose ``margin`` says how far the worst sample was from
violation (negative: violated), so that a search can steer toward near-violations. Trace
properties take their margins at every accepted integration step; state properties sample the
vector field without simulating.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from controller.designs import Design

if TYPE_CHECKING:
    from verification.properties.stl import Requirement

Array = NDArray[np.float64]


@dataclass(frozen=True)
class Verdict:
    """Outcome of one property on one trace or one set of sampled states.

    ``status`` is ``holds``, ``violated``, ``inconclusive`` (the trace ended before the
    horizon for a reason that says nothing about the property), ``not testable`` (the
    claim cannot be decided on any finite trace; see :func:`convergence`) or ``not
    applicable`` (the scenario's design makes no such claim, e.g. ``barrier`` on a design
    without a barrier; :func:`not_applicable`). ``margin`` is the
    worst margin (negative when violated), ``time`` when it occurred (``nan`` for state
    properties), and ``series`` the margin at every accepted step, for trace properties; for
    state properties the margin at each sampled state (the least over its checks), at the
    sampled times ``series_time``. ``requirement`` is the STL requirement a verdict is of,
    for a property that is one: what the re-checks, the counterexample file and the recording
    read its formula and unit from.
    """

    name: str
    status: str
    margin: float
    time: float
    detail: str
    series: Array | None = field(default=None, repr=False, compare=False)
    series_time: Array | None = field(default=None, repr=False, compare=False)
    requirement: Requirement | None = field(default=None, repr=False, compare=False)

    @property
    def violated(self) -> bool:
        """Whether the property failed."""
        return self.status == "violated"


def not_applicable(name: str, design: Design) -> Verdict:
    """The verdict of a property the design makes no claim of: never ``holds``."""
    return Verdict(
        name,
        "not applicable",
        math.inf,
        math.nan,
        f"the {design.name} design makes no such claim ({design.summary})",
    )


def _worst_sample(
    name: str, candidates: list[tuple[Array, Callable[[int], str]]], t: Array
) -> Verdict:
    """The state-property verdict of the lowest margin among ``(margins, describe)`` pairs.

    Its series is each sample's least margin over the pairs, at the sampled times ``t``.
    """
    worst, detail = math.inf, ""
    for margin, describe in candidates:
        j = int(np.argmin(margin))
        if margin[j] < worst:
            worst, detail = float(margin[j]), describe(j)
    series = np.min([margin for margin, _ in candidates], axis=0)
    status = "violated" if worst < 0 else "holds"
    return Verdict(name, status, worst, math.nan, detail, series, np.asarray(t, float))


def _verdict(
    name: str,
    series: Array,
    t: Array,
    detail: str,
    ended_early: bool = False,
    unjudged: NDArray[np.bool_] | None = None,
) -> Verdict:
    """The verdict of a margin series; a non-finite margin counts as a violation (-1).

    ``unjudged`` marks steps no margin could be computed for (they are left out of the
    minimum); a property that is not violated elsewhere is then ``inconclusive``, like one on
    a run that ended early: what was not looked at cannot be said to hold.
    """
    finite = np.where(np.isfinite(series), series, -1.0)
    if unjudged is not None and unjudged.any():
        finite = np.where(unjudged, np.inf, finite)
        detail += f" ({int(unjudged.sum())} steps could not be judged)"
        ended_early = True
    k = int(np.argmin(finite))
    margin = float(finite[k])
    if not math.isfinite(margin):
        return Verdict(name, "inconclusive", 0.0, float(t[0]), detail, finite)
    status = "violated" if margin < 0 else ("inconclusive" if ended_early else "holds")
    return Verdict(name, status, margin, float(t[k]), detail, finite)


def _dispatch(
    table: dict[str, Callable[[], Verdict]], names: tuple[str, ...], design: Design, kind: str
) -> dict[str, Verdict]:
    """Each of ``names`` checked by ``table``, or not applicable to ``design``.

    Raises
    ------
    ValueError
        For a name that is no property of ``kind``: a catalogued property without its check
        here, or a name of the other kind.
    """
    unknown = [name for name in names if name not in table]
    if unknown:
        raise ValueError(f"no {kind} property {unknown[0]!r}; {kind} properties: {list(table)}")
    return {
        name: not_applicable(name, design) if name in design.not_applicable else table[name]()
        for name in names
    }
