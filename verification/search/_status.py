"""The algebra of statuses: a property's status, from everything the searches saw of it.

A check keeps one :class:`Tally` per property: every example any search (or the i.i.d. phase)
judged, counted once, and the re-checks of its violations. Its status (one of
:data:`verification.catalog.STATUSES`, whose texts ``summary.json`` repeats) follows in three
steps, each a function here: :func:`status_of` reads the tally; :func:`judged_enough` turns a
``holds`` that rests on too few judged examples into ``inconclusive``; :func:`audited` turns a
status that rests on the fast path alone into ``harness defect`` when the audit found the fast
path unfaithful. :func:`property_status` is the three in order, as a check applies them.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace
from typing import Any

from controller import Scenario
from verification import catalog
from verification.properties import Verdict
from verification.rechecks import Audit
from verification.scenarios import SampledStates
from verification.search._results import Counterexample


@dataclass
class Tally:
    """Everything every search saw of one property, whichever search drew the example."""

    examples: int = 0
    held: int = 0
    untestable: int = 0
    inapplicable: int = 0
    min_margin: float = math.inf
    started: bool = False
    searched: bool = False
    counterexample: Counterexample | None = None
    checked: list[Counterexample] = field(default_factory=list)
    seen: list[tuple[Scenario, SampledStates | None, Verdict]] = field(default_factory=list)
    judged: set[tuple[Scenario, bytes | None]] = field(default_factory=set)
    violated: int = 0  # judged examples that violate it (``seen`` adds the i.i.d. phase's)
    first_violation: float | None = None
    recorded: float | None = None

    @property
    def violations(self) -> int:
        """The distinct violating examples seen, by the searches and the i.i.d. phase."""
        return len(self.seen)

    def judge(self, scenario: Scenario, states: SampledStates | None, verdict: Verdict) -> None:
        """Count one example's verdict, once however often it is evaluated.

        It is counted once also however much of its horizon it is evaluated on.
        """
        key = (scenario, None if states is None else states.t.tobytes() + states.y.tobytes())
        if key in self.judged:
            return
        self.judged.add(key)
        self.examples += 1
        self.held += verdict.status == "holds"
        self.untestable += verdict.status == "not testable"
        self.inapplicable += verdict.status == "not applicable"
        if verdict.violated:
            self.violated += 1
            self.witness(scenario, verdict, states)
        else:
            self.min_margin = min(self.min_margin, verdict.margin)

    def witness(
        self, scenario: Scenario, verdict: Verdict, states: SampledStates | None = None
    ) -> None:
        """Keep a violating example for the re-checks, whichever phase saw it."""
        self.seen.append((scenario, states, replace(verdict, series=None)))
        self.min_margin = min(self.min_margin, verdict.margin)
        if self.first_violation is None:
            self.first_violation = time.perf_counter()


def status_of(tally: Tally) -> str:
    """A property's status from everything the searches saw of it.

    This is before the judged share and the audit are weighed (:func:`judged_enough`,
    :func:`audited`).

    Violations decide first: one re-check that found the fast path unfaithful makes it
    ``harness defect``, one confirmed ``violated``; ``spurious-only`` needs every violation
    re-checked and shown spurious, anything less is ``unresolved``. Without violations, a search
    that did not finish says so (``interrupted``, ``not searched``); otherwise ``holds`` if any
    example held, else ``not testable`` or ``not applicable`` if some example was, else
    ``inconclusive``.

    Parameters
    ----------
    tally
        What the searches and the i.i.d. phase saw of the property.

    Returns
    -------
    str
        One of :data:`verification.catalog.STATUSES`.
    """
    if tally.violations:
        if any(c.outcome == "disagreement" for c in tally.checked):
            return "harness defect"
        if any(c.confirmed for c in tally.checked):
            return "violated"
        every = len(tally.checked) == tally.violations
        spurious = all(c.outcome == "spurious" for c in tally.checked)
        return "spurious-only" if every and spurious else "unresolved"
    if not tally.searched:
        return "interrupted" if tally.started else "not searched"
    if tally.untestable and not tally.held:
        return "not testable"
    if tally.inapplicable and not tally.held:
        return "not applicable"
    return "holds" if tally.held else "inconclusive"


#: The least share of its examples (and of its i.i.d. draws) a property must have judged for
#: a ``holds``: what was not looked at cannot be said to hold, and a majority not looked at
#: leaves the claim open.
JUDGED_SHARE = 0.5


def judged_shares(tally: Tally, iid: dict[str, Any] | None) -> tuple[float, float | None]:
    """The shares of a property's search examples and of its i.i.d. draws that were judged.

    Judged is ``holds`` or ``violated``; the shares are of those it applies to (``not testable`` and
    ``not applicable`` by design are left out), and 1 where there were none.
    """
    applicable = tally.examples - tally.untestable - tally.inapplicable
    search = (tally.held + tally.violated) / applicable if applicable > 0 else 1.0
    if iid is None:
        return search, None
    drawn = int(iid.get("n", 0)) + int(iid.get("inconclusive", 0))
    return search, (int(iid.get("n", 0)) / drawn if drawn else 1.0)


#: The share an STL requirement (:mod:`verification.properties.stl`) must have judged: all. A run it
#: could not judge ended before the horizon, at the design's barrier (where the controller is
#: undefined: the built-in ``barrier`` calls such a stop a violation) or by diverging, and the
#: formula says nothing of what the loop would have done after; leaving out exactly the runs
#: that failed would make ``holds`` a selection.
REQUIREMENT_JUDGED_SHARE = 1.0


def judged_enough(
    status: str, tally: Tally, iid: dict[str, Any] | None, share: float = JUDGED_SHARE
) -> str:
    """The status, or ``inconclusive`` for a ``holds`` that rests on too few judged examples.

    ``inconclusive`` for a ``holds`` that rests on fewer than ``share`` of its examples or of its
    i.i.d. draws (:data:`JUDGED_SHARE`; :data:`REQUIREMENT_JUDGED_SHARE` for an STL requirement);
    the status itself otherwise.
    """
    if status != "holds":
        return status
    search, drawn = judged_shares(tally, iid)
    enough = search >= share and (drawn is None or drawn >= share)
    return status if enough else "inconclusive"


#: Statuses that rest on the fast path alone, which an audit that found it unfaithful undoes
#: (``violated`` is confirmed on controller/ too; ``not testable`` and ``not applicable`` hold
#: of any implementation).
KERNEL_ONLY = (
    "holds", "spurious-only", "unresolved", "inconclusive", "interrupted", "not searched"
)  # fmt: skip


def audited(status: str, audit: Audit) -> str:
    """The status, or ``harness defect`` where the audit found the kernel unfaithful.

    ``harness defect`` for a status that rests on the kernel alone when the audit found the kernel's
    field to differ from ``controller/``'s; the status itself otherwise.
    """
    return "harness defect" if audit.disagrees and status in KERNEL_ONLY else status


def property_status(name: str, tally: Tally, iid: dict[str, Any] | None, audit: Audit) -> str:
    """The status ``summary.json`` gives property ``name``.

    It is :func:`status_of` its tally, then :func:`judged_enough`, then :func:`audited`.

    Parameters
    ----------
    name
        The property; an STL requirement must have judged :data:`REQUIREMENT_JUDGED_SHARE` of
        its examples, every other property :data:`JUDGED_SHARE`.
    tally
        What the searches and the i.i.d. phase saw of it.
    iid
        Its i.i.d. figures (``{"n", "inconclusive", ...}``), or ``None`` without that phase.
    audit
        The check's audit of the fast path against ``controller/``.

    Returns
    -------
    str
        One of :data:`verification.catalog.STATUSES`.
    """
    # A property the catalog does not hold is an STL requirement of the check.
    share = JUDGED_SHARE if name in catalog.PROPERTIES else REQUIREMENT_JUDGED_SHARE
    return audited(judged_enough(status_of(tally), tally, iid, share), audit)
