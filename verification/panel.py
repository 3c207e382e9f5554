"""What a recording's verdict panel says besides the trace.

That is the outcome, the claim and both re-checks in words, and the scenario's changes from the
search's base.

Kept apart from :mod:`verification.recordings._recording`, which loads Rerun (half a second or
more), so that a search can state a panel in its own process and have the file written in another
(:mod:`verification.recordings._aside`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

#: The headline of each re-check outcome, as the verdict panel shows it.
HEADLINES = {
    "confirmed": "CONFIRMED: the claim is violated",
    "spurious": "SPURIOUS: a numerical artifact of the fast path, not a violation",
    "unresolvable": "UNRESOLVABLE: neither a crossing nor an artifact can be shown",
    "inconclusive": "INCONCLUSIVE: the re-check ended early, for another reason",
    "disagreement": "HARNESS DEFECT: the fast path and controller/ disagree",
}


@dataclass(frozen=True)
class Panel:
    """What the verdict panel says about a counterexample, besides what the trace shows.

    ``outcome`` is one of :data:`HEADLINES`; ``kind`` says what happened (``"at the initial
    condition"``, ``"crossed"``, ``"finite-time blow-up"``, ``"reached within round-off"``, or
    ``""`` for state properties) and ``what_happened`` explains it in a sentence or two.
    ``confirmation`` and ``faithfulness`` are the two re-checks, one line each; ``changes``
    the scenario's changes from the base scenario (:func:`scenario_changes`).

    Raises
    ------
    ValueError
        For an unknown outcome.
    """

    claim: str
    design: str
    law: str
    outcome: str
    kind: str
    what_happened: str
    confirmation: str
    faithfulness: str
    changes: tuple[str, ...]

    def __post_init__(self) -> None:
        if self.outcome not in HEADLINES:
            raise ValueError(f"unknown outcome {self.outcome!r}; expected one of {list(HEADLINES)}")

    @property
    def headline(self) -> str:
        """The outcome in capitals, with what it means."""
        return HEADLINES[self.outcome]


def _shown(value: Any) -> str:
    if isinstance(value, bool) or value is None:
        return str(value)
    if isinstance(value, int | float):
        return f"{value:.4g}"
    if isinstance(value, list | tuple):
        return "(" + ", ".join(_shown(v) for v in value) + ")"
    return str(value)


def scenario_changes(base: dict[str, Any], scenario: dict[str, Any]) -> tuple[str, ...]:
    """The fields in which ``scenario`` differs from ``base``, as ``"path: old -> new"`` lines.

    Both are :func:`verification.rechecks.scenario_to_json` dictionaries; nested
    dictionaries are compared field by field (``"gains.Kv: (1, 1) -> (1, 0.5)"``), numbers
    shown with 4 significant digits, a field present on one side only as ``(absent)``.
    """
    lines: list[str] = []

    def walk(old: Any, new: Any, path: str) -> None:
        if isinstance(old, dict) and isinstance(new, dict):
            for key in list(old) + [k for k in new if k not in old]:
                walk(old.get(key, _ABSENT), new.get(key, _ABSENT), f"{path}.{key}" if path else key)
        elif old != new:
            lines.append(f"{path}: {_shown(old)} -> {_shown(new)}")

    walk(base, scenario, "")
    return tuple(lines)


class _Absent:
    def __str__(self) -> str:
        return "(absent)"


_ABSENT = _Absent()
