"""``summary.json``, one schema: what a check writes and how every reader reads it.

The writer is :meth:`CheckSummary.to_json`, from a check's own results (:class:`PropertyResult`
and :class:`Counterexample`, the re-checked violations). The reader is :class:`Summary`:
:meth:`Summary.from_json` checks every field a reader uses, once, and names the file and the
field when one is missing or of the wrong type; readers then use attributes, not ``get`` and
``isinstance``. ``raw`` keeps the document as written (coverage, audit, versions and each
counterexample's own fields), so nothing is lost in reading it. Both live here so that a change
to one is seen next to the other; a test reads back through :class:`Summary` what
:meth:`CheckSummary.to_json` writes.

A top-level ``torque_limit`` (``[N, N]``, N m per joint) is written only when the check's base
scenario had one: its absence is the ideal actuator the theorem assumes, so summaries written
before limits existed read as they did.
"""

from __future__ import annotations

import builtins
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from controller.designs import DEFAULT
from verification.catalog import STATUSES


@dataclass(frozen=True)
class Counterexample:
    """A failing example of one property, re-checked, and where it was saved.

    ``outcome`` is the artifact re-check's (:data:`verification.rechecks._counterexample.OUTCOMES`),
    or ``disagreement`` when it confirmed the violation and the independent ``controller/`` path did
    not (``faithfulness`` says what that path found); ``kind`` says what the run did at the
    violation (:data:`verification.rechecks._counterexample.KINDS`, empty for state properties) and
    ``what_happened`` says it in a sentence; ``recording`` and ``json`` are file names relative to
    the folder of the search's ``summary.json``, so that a copied or committed folder still works.
    """

    property: str
    scenario: dict[str, Any]
    margin: float
    time: float
    detail: str
    outcome: str
    confirmation: str
    faithfulness: str
    recording: str | None
    json: str
    shrunk: bool
    kind: str = ""
    what_happened: str = ""

    @builtins.property  # the field ``property`` shadows the builtin in this class body
    def confirmed(self) -> bool:
        """Whether the independent re-check reproduced the violation."""
        return self.outcome == "confirmed"

    def to_json(self) -> dict[str, Any]:
        """The counterexample's entry in ``summary.json``."""
        return {
            "scenario": self.scenario,
            "recording": self.recording,
            "json": self.json,
            "confirmed": self.confirmed,
            "outcome": self.outcome,
            "confirmation": self.confirmation,
            "faithfulness": self.faithfulness,
            "margin": self.margin,
            "time": self.time if math.isfinite(self.time) else None,
            "detail": self.detail,
            "kind": self.kind,
            "what_happened": self.what_happened,
            "shrunk": self.shrunk,
        }


@dataclass(frozen=True)
class PropertyResult:
    """What the searches found for one property.

    ``status`` is one of :data:`STATUSES`. Every example any search drew counts, whichever
    property's search drew it: a property ``holds`` only if none of them violated it.
    ``violations`` counts the distinct violating examples and ``checked`` the confirmations run
    on them (the property's own shrunk example first, then the worst others).
    """

    name: str
    claim: str
    status: str
    examples: int
    min_margin: float
    counterexample: Counterexample | None
    violations: int = 0
    checked: tuple[Counterexample, ...] = ()
    inconclusive: int = 0
    first_violation_seconds: float | None = None
    counterexample_seconds: float | None = None
    iid: dict[str, Any] | None = None


@dataclass(frozen=True)
class CheckSummary:
    """The outcome of one check: every property's searches over one base scenario and law.

    ``examples`` counts the distinct examples simulated by all searches together;
    ``examples_per_search`` is the budget of each property's search (Hypothesis's
    ``max_examples``). ``state`` is ``finished``, or ``interrupted`` when the check was stopped
    early: the results are then what was found until that moment.
    """

    scenario: str
    law: str
    seed: int
    examples: int
    examples_per_search: int
    seconds: float
    properties: dict[str, PropertyResult] = field(default_factory=dict)
    state: str = "finished"
    #: Further top-level entries of ``summary.json``: the i.i.d. phase (``iid``), ``coverage``.
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def violated(self) -> bool:
        """Whether any property has a confirmed counterexample."""
        return any(r.status == "violated" for r in self.properties.values())

    def to_json(self) -> dict[str, Any]:
        """The ``summary.json`` content."""
        out: dict[str, Any] = {
            "scenario": self.scenario,
            "law": self.law,
            "seed": self.seed,
            "state": self.state,
            "examples": self.examples,
            "examples_per_search": self.examples_per_search,
            "seconds": round(self.seconds, 3),
            "examples_per_second": round(self.examples / self.seconds, 2) if self.seconds else None,
            "statuses": STATUSES,
            "properties": {},
        }
        for name, result in self.properties.items():
            entry: dict[str, Any] = {
                "claim": result.claim,
                "status": result.status,
                "examples": result.examples,
                "inconclusive": result.inconclusive,
                "violations": result.violations,
                "checked": [
                    {"json": c.json, "outcome": c.outcome, "margin": c.margin}
                    for c in result.checked
                ],
                "min_margin": result.min_margin if math.isfinite(result.min_margin) else None,
                "seconds_to_first_violation": _rounded(result.first_violation_seconds),
                "seconds_to_counterexample": _rounded(result.counterexample_seconds),
            }
            if result.iid is not None:
                entry["iid"] = result.iid
            if result.counterexample is not None:
                entry.update(result.counterexample.to_json())
            out["properties"][name] = entry
        out.update(self.extra)
        return out


def versions() -> dict[str, str]:
    """Python's and the numerical packages' versions.

    A seed gives the same examples under the same Hypothesis (its generation changes between
    releases) and the same numbers.
    """
    import platform
    from importlib import metadata

    out = {"python": platform.python_version()}
    for package in ("hypothesis", "numpy", "scipy", "numba"):
        out[package] = metadata.version(package)
    return out


def _rounded(seconds: float | None) -> float | None:
    return None if seconds is None else round(seconds, 3)


#: The design a summary without a ``design`` field is of (written before designs existed): the
#: paper's.
PAPER_DESIGN = DEFAULT


class SummaryError(ValueError):
    """A ``summary.json`` a reader cannot use: the message names the file and the field."""


def _number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


@dataclass(frozen=True)
class PropertyEntry:
    """One property's entry: its status and the figures the tables show.

    ``min_margin`` is ``None`` when no example was judged (or the margin was not finite);
    ``counterexample`` (the summary's ``json``) and ``time`` are the counterexample's file and
    violation time, when there is one;
    ``checked`` the files of every re-check; ``iid`` the i.i.d. figure
    (``{"n", "violations", "upper_95", "inconclusive", ...}``) when the check drew any.
    """

    status: str
    claim: str = ""
    examples: int = 0
    min_margin: float | None = None
    iid: dict[str, Any] | None = None
    counterexample: str | None = None
    time: float | None = None
    detail: str = ""
    checked: tuple[str, ...] = ()
    raw: dict[str, Any] = field(default_factory=dict, repr=False, compare=False)

    @classmethod
    def from_json(cls, data: Any, where: str) -> PropertyEntry:
        """The entry ``data``; ``where`` names it in errors.

        Raises
        ------
        SummaryError
            Naming ``where`` and the field.
        """
        if not isinstance(data, dict):
            raise SummaryError(f"{where}: a JSON object is expected")
        if not isinstance(data.get("status"), str):
            raise SummaryError(f"{where}: 'status' must be a string")
        margin = data.get("min_margin")
        if margin is not None and not _number(margin):
            raise SummaryError(f"{where}: 'min_margin' must be a number or null")
        iid = data.get("iid")
        if iid is not None and not isinstance(iid, dict):
            raise SummaryError(f"{where}: 'iid' must be an object or absent")
        checked = data.get("checked", [])
        if not isinstance(checked, list) or not all(isinstance(c, dict) for c in checked):
            raise SummaryError(f"{where}: 'checked' must be a list of objects")
        time = data.get("time")
        return cls(
            status=data["status"],
            claim=str(data.get("claim") or ""),
            examples=int(data.get("examples") or 0),
            min_margin=float(margin) if margin is not None and math.isfinite(margin) else None,
            iid=iid,
            counterexample=data["json"] if isinstance(data.get("json"), str) else None,
            time=float(time) if isinstance(time, int | float) else None,
            detail=str(data.get("detail") or ""),
            checked=tuple(c["json"] for c in checked if isinstance(c.get("json"), str)),
            raw=data,
        )

    @property
    def files(self) -> tuple[str, ...]:
        """The counterexample files the entry refers to: its own, then each re-check's."""
        own = (self.counterexample,) if self.counterexample else ()
        return own + tuple(f for f in self.checked if f != self.counterexample)


@dataclass(frozen=True)
class Summary:
    """One check's ``summary.json``: its axes, its state and each property's entry.

    ``cell`` is the campaign cell's ``{"id", ...axes}`` when a campaign wrote it.
    """

    scenario: str
    law: str
    seed: int
    examples: int
    seconds: float
    properties: dict[str, PropertyEntry]
    state: str = "finished"
    design: str = PAPER_DESIGN
    cell: dict[str, Any] | None = None
    #: The actuators' limit per joint in N m the base scenario had (``None``: none).
    torque_limit: tuple[float, float] | None = None
    raw: dict[str, Any] = field(default_factory=dict, repr=False, compare=False)

    @classmethod
    def from_json(cls, data: Any, where: str) -> Summary:
        """The summary ``data``; ``where`` (its path) names it in errors.

        Raises
        ------
        SummaryError
            Naming ``where`` and what is missing or wrong.
        """
        if not isinstance(data, dict):
            raise SummaryError(f"{where} is not a summary: a JSON object is expected")
        for key in ("scenario", "law", "examples", "seconds", "seed"):
            if key not in data:
                raise SummaryError(f"{where} is not a summary: no {key!r}")
        if not isinstance(data["scenario"], str) or not isinstance(data["law"], str):
            raise SummaryError(f"{where} is not a summary: 'scenario' and 'law' must be strings")
        if not all(_number(data[k]) for k in ("examples", "seconds", "seed")):
            raise SummaryError(
                f"{where} is not a summary: 'examples', 'seconds' and 'seed' must be numbers"
            )
        entries = data.get("properties")
        if not isinstance(entries, dict):
            raise SummaryError(f"{where} is not a summary: 'properties' must map names to entries")
        cell = data.get("cell")
        limit = data.get("torque_limit")
        if limit is not None and not (
            isinstance(limit, list) and len(limit) == 2 and all(_number(v) for v in limit)
        ):
            raise SummaryError(
                f"{where} is not a summary: 'torque_limit' must be two numbers, got {limit!r}"
            )
        return cls(
            scenario=data["scenario"],
            law=data["law"],
            seed=int(data["seed"]),
            examples=int(data["examples"]),
            seconds=float(data["seconds"]),
            properties={
                str(name): PropertyEntry.from_json(entry, f"{where}: property {name!r}")
                for name, entry in entries.items()
            },
            state=str(data.get("state", "finished")),
            design=str(data.get("design", PAPER_DESIGN)),
            cell=cell if isinstance(cell, dict) else None,
            torque_limit=None if limit is None else (float(limit[0]), float(limit[1])),
            raw=data,
        )

    @classmethod
    def read(cls, path: Path) -> Summary:
        """The summary at ``path``.

        Raises
        ------
        OSError
            If it cannot be read.
        SummaryError
            If it is not JSON or not a summary, naming the file and the field.
        """
        try:
            data = json.loads(path.read_text(encoding="utf-8"))
        except ValueError as error:
            raise SummaryError(f"{path} is not a summary: {error}") from error
        return cls.from_json(data, str(path))

    @property
    def finished(self) -> bool:
        """Whether the check ran to its end."""
        return self.state == "finished"

    def statuses(self) -> dict[str, str]:
        """Each property's status."""
        return {name: entry.status for name, entry in self.properties.items()}

    def to_json(self) -> dict[str, Any]:
        """The document as it was written."""
        return self.raw
