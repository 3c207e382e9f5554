"""The claim model: what a claim is, the statuses it may have, and the evidence a status rests on.

Frozen data and the one rule that orders statuses (:func:`worst`); nothing here reads a file or
runs a check, so the paper's claims (:mod:`._paper`) and the derivation (:mod:`._registry`) can
share it.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

from controller.designs import CHECK_POINTS
from verification.catalog import PROPERTIES
from verification.search import PAPER_DESIGN

#: The laws a claim is judged under: the printed law (28) first, then the sign-corrected one.
JUDGED_LAWS = ("paper", "sign-corrected")
#: The sampled check of a design's shape beside the proof of Lemma 1's premises, and the points
#: of xi it samples (:func:`controller.designs.check_design`).
DESIGN_CHECK = "design-check"
SHAPE_POINTS = CHECK_POINTS
#: The one column of a claim that does not depend on the adaptation law.
ANY_LAW = "any law"
#: The design the headline claim compares the paper's with (constant limits, refs [11]-[12]).
CONSTANT_BARRIER = "constant-barrier"

#: An actuator's limit per joint in N m, as a scenario holds it (``None``: unlimited).
TorqueLimit = tuple[float, float] | None


def limit_text(limit: tuple[float, float]) -> str:
    """``5`` for the same limit on both joints, else ``5,20`` (N m)."""
    return f"{limit[0]:g}" if limit[0] == limit[1] else f"{limit[0]:g},{limit[1]:g}"


def column_label(law: str, limit: TorqueLimit) -> str:
    """A claim's column: the law, and under a torque limit ``paper, tau_max 5 N m``."""
    return law if limit is None else f"{law}, tau_max {limit_text(limit)} N m"


#: A claim's statuses, the worst first: a claim's cell is the worst of the evidence that counts.
CLAIM_STATUSES = {
    "violated": "a check found a confirmed violation (for searches: confirmed by an independent "
    "integrator)",
    "harness defect": "a search's violation was not reproduced by the independent controller/ "
    "implementation: a defect of the harness, not of the paper",
    "unresolved": "violations were seen, none confirmed, not all shown to be artifacts",
    "inconclusive": "no example could be judged",
    "interrupted": "a search that bears on it was stopped before it finished",
    "not searched": "a search that bears on it did not run",
    "not measured": "no evidence: no summary, run or file covers it",
    "premise fails": "the claim is an implication whose premise is violated, so it asserts nothing "
    "on the scenarios searched (Lemma 1 under a law where (10) fails)",
    "not testable": "no finite run can decide it (an asymptotic claim without a rate)",
    "not applicable": "the property does not apply to the design searched",
    "spurious-only": "every violation seen was re-checked and shown to be a numerical artifact",
    "holds": "every check that bears on it found no violation",
    "proved": "a proof covers it on the region its evidence states (an exact identity, or ball "
    "arithmetic over boxes that cover the region), and every sampled check beside it holds",
}
_ORDER = {status: rank for rank, status in enumerate(CLAIM_STATUSES)}


def worst(statuses: Iterable[str]) -> str:
    """The worst of ``statuses`` in the order of :data:`CLAIM_STATUSES`; ``not measured`` if none.

    Raises
    ------
    ValueError
        For a status that is not a key of :data:`CLAIM_STATUSES`.
    """
    found = list(statuses)
    unknown = [s for s in found if s not in _ORDER]
    if unknown:
        raise ValueError(f"unknown status {unknown[0]!r}; known: {', '.join(CLAIM_STATUSES)}")
    return min(found, key=_ORDER.__getitem__) if found else "not measured"


@dataclass(frozen=True)
class Source:
    """Where a claim is made in the paper."""

    section: str
    equation: str = ""
    figure: str = ""

    def __str__(self) -> str:
        return ", ".join(part for part in (self.section, self.equation, self.figure) if part)


#: What a claim's checks cover around each base scenario.
SPACE_KINDS = {
    "searched": "searched around",
    "run": "the run of",
    "workspace": "the workspace (states of the region) of",
    "feasible set": "the initial positions at rest of",
    "shape": "each design's shape E(xi) on the interval of xi, whatever the scenario, as in",
}


@dataclass(frozen=True)
class Space:
    """The scenarios a claim's checks cover.

    ``scenarios`` are base scenarios (names of :data:`controller.SCENARIOS`), ``laws`` the
    adaptation laws (empty: the claim does not depend on the law), ``designs`` the controller
    designs. ``kind`` is a key of :data:`SPACE_KINDS`: what around each base is covered.
    """

    scenarios: tuple[str, ...]
    laws: tuple[str, ...] = JUDGED_LAWS
    designs: tuple[str, ...] = (PAPER_DESIGN,)
    kind: str = "searched"

    def __post_init__(self) -> None:
        if self.kind not in SPACE_KINDS:
            raise ValueError(f"unknown space kind {self.kind!r}; known: {', '.join(SPACE_KINDS)}")

    def __str__(self) -> str:
        how = SPACE_KINDS[self.kind]
        laws = f"laws {', '.join(f'`{law}`' for law in self.laws)}" if self.laws else ANY_LAW
        return f"{how} {', '.join(self.scenarios)}; {laws}; design {', '.join(self.designs)}"


@dataclass(frozen=True)
class Claim:
    """One claim of the paper.

    ``checks`` are property names of the harness (read from the summaries) or names of
    :data:`NUMERICAL_CHECKS`. ``derivation`` says how the status follows from them:
    ``worst`` (the worst status of the checks), ``lemma`` (Lemma 1: see :func:`lemma_status`) or
    ``headline`` (from ``feasible-set.json``). ``step`` names the proof step a claim is about
    (``"(19)"``): a search's ``proof_steps`` violation counts for it only when its
    counterexample names that step.
    """

    id: str
    source: Source
    statement: str
    checks: tuple[str, ...]
    space: Space
    derivation: str = "worst"
    step: str = ""

    @property
    def columns(self) -> tuple[str, ...]:
        """The columns of its status: one per law, or :data:`ANY_LAW`."""
        return self.space.laws or (ANY_LAW,)


@dataclass(frozen=True)
class Evidence:
    """One piece of evidence for one column of a claim.

    ``check`` is a property or numerical check; ``summary`` and ``counterexample`` are paths
    relative to the folder of the registry's JSON file (``None`` for numerical checks);
    ``counts`` is false when it is shown but does not bear on the claim (a ``proof_steps``
    violation at another step than the claim's); ``iid`` is a summary's i.i.d. campaign figure
    ``{"n", "violations", "upper_95"}``, when it has one. ``torque_limit`` is the actuators'
    limit the evidence was obtained under (``None``: none, the theorem's ideal actuator).
    """

    check: str
    scenario: str
    law: str
    design: str
    status: str
    detail: str = ""
    summary: str | None = None
    counterexample: str | None = None
    min_margin: float | None = None
    iid: dict[str, Any] | None = None
    counts: bool = True
    torque_limit: TorqueLimit = None
    #: Whether the counterexample's violation is certified by a validated integration
    #: (``None``: no certificate in its file).
    certified: bool | None = None

    def to_json(self) -> dict[str, Any]:
        """Its entry in ``claims.json`` (``torque_limit`` only where there is one)."""
        limit: dict[str, Any] = {}
        if self.torque_limit is not None:
            limit["torque_limit"] = list(self.torque_limit)
        if self.certified is not None:
            limit["certified"] = self.certified
        return {
            "check": self.check,
            "scenario": self.scenario,
            "law": self.law,
            "design": self.design,
            "status": self.status,
            "detail": self.detail,
            "summary": self.summary,
            "counterexample": self.counterexample,
            "min_margin": self.min_margin,
            "iid": self.iid,
            "counts": self.counts,
            **limit,
        }


@dataclass(frozen=True)
class ClaimCell:
    """A claim's status under one law (or :data:`ANY_LAW`), and the evidence it comes from."""

    status: str
    evidence: tuple[Evidence, ...]

    @property
    def confidence(self) -> str | None:
        """How much evidence a ``holds`` rests on, in one line (``None`` for other statuses).

        Where i.i.d. draws bear on it, the weakest of their Clopper-Pearson bounds ("0 of
        1,992; p <= 1.5e-3 (bounded on paper-static, the weakest of 4)"); a search without an
        i.i.d. phase is named as carrying none. Where only the base runs or exact areas bear on
        it, the claim is about those runs (a figure of the paper) and is said to be
        deterministic: checked on the runs themselves, under two integrators. A ``proved``
        names its proofs and the sampled checks beside it.
        """
        if self.status == "proved":
            proofs = sorted({e.check for e in self.evidence if e.check.startswith("proof:")})
            sampled = self._sampled().confidence
            beside = f"; sampled beside it: {sampled}" if self._sampled().evidence else ""
            return f"proved by {', '.join(proofs)} on the region each states{beside}"
        if self.status != "holds":
            return None
        from verification.iid import describe

        counted, drawn = self._drawn()
        bare = [e for e in counted if e.check in PROPERTIES and e not in drawn]
        parts = []
        if drawn:
            weakest = max(drawn, key=lambda e: float(e.iid["upper_95"]))  # type: ignore[index]
            among = f", the weakest of {len(drawn)}" if len(drawn) > 1 else ""
            where = f"{weakest.check} on {weakest.scenario}{among}"
            parts.append(f"{describe(weakest.iid or {})} ({where})")
        parts += [f"no i.i.d. figure for {e.check} on {e.scenario}" for e in bare]
        shapes = sorted({e.design for e in counted if e.check == DESIGN_CHECK})
        if shapes:
            parts.append(f"{DESIGN_CHECK} at {SHAPE_POINTS:,} points of xi of {', '.join(shapes)}")
        if not parts:  # a claim about the base runs, or the headline's exact areas
            runs = sorted({e.check for e in counted if e.check.startswith("run:")})
            integrated = [r for r in runs if not r.startswith("run:(")]
            twice = "; each agrees under the fast path and DOP853" if integrated else ""
            parts.append(
                f"deterministic: the base runs themselves ({', '.join(runs)}{twice})"
                if runs
                else "deterministic: exact areas of the designs' start boxes"
            )
        return "; ".join(parts)

    def _sampled(self) -> ClaimCell:
        """A ``proved`` cell's sampled evidence, as the ``holds`` it is on its own."""
        rest = tuple(e for e in self.evidence if not e.check.startswith("proof:"))
        return ClaimCell("holds", rest)

    def _drawn(self) -> tuple[list[Evidence], list[Evidence]]:
        """The evidence a ``holds`` counts, and those of it with an i.i.d. figure.

        The second list also holds the evidence of other proof steps with an i.i.d. figure.
        """
        counted = [e for e in self.evidence if e.counts and e.status == "holds"]
        # A proof_steps search violated at another step bears on a step's claim by its figure
        # for that step.
        other_step = [e for e in self.evidence if not e.counts]
        drawn = [e for e in counted + other_step if isinstance(e.iid, dict) and e.iid.get("n")]
        return counted, drawn

    @property
    def figure(self) -> str:
        """The cell's figure in a few characters, for the one-screen matrix.

        A ``holds``: the weakest i.i.d. bound ("p ≤ 1.5e-3", with the judged share where not
        every draw was judged), "no i.i.d." if a search bearing on it drew none, or what a
        deterministic claim rests on. A ``violated``: the largest i.i.d. share of violations
        among its searches ("870 of 1,982"), or "confirmed", followed by ", certified" where a
        counterexample that counts has a validated enclosure below zero. A ``proved``: that of
        the sampled checks beside its proofs, as a ``holds``. Other statuses: nothing.
        """
        if self.status == "proved":
            return self._sampled().figure
        if self.status == "violated":
            seen = [
                e.iid
                for e in self.evidence
                if e.status == "violated" and isinstance(e.iid, dict) and e.iid.get("n")
            ]
            certain = any(e.certified for e in self.evidence if e.counts and e.status == "violated")
            suffix = ", certified" if certain else ""
            if not seen:
                return "confirmed" + suffix
            most = max(seen, key=lambda f: f["violations"] / f["n"])
            return f"{most['violations']:,} of {most['n']:,}{suffix}"
        if self.status != "holds":
            return ""
        counted, drawn = self._drawn()
        if drawn:
            weakest = max(drawn, key=lambda e: float(e.iid["upper_95"]))  # type: ignore[index]
            iid = weakest.iid or {}
            mantissa, exponent = f"{float(iid['upper_95']):.1e}".split("e")
            text = f"p ≤ {mantissa}e{int(exponent)}"
            unjudged = iid.get("inconclusive") or 0
            if unjudged:
                text += f", {iid['n'] / (iid['n'] + unjudged):.0%} judged"
            return text
        if any(e.check in PROPERTIES for e in counted):
            return "no i.i.d."
        if any(e.check == DESIGN_CHECK for e in counted):
            return "sampled xi"
        return "paper's runs" if any(e.check.startswith("run:") for e in counted) else "exact"


@dataclass(frozen=True)
class ClaimStatus:
    """A claim with its status in every column."""

    claim: Claim
    cells: dict[str, ClaimCell]

    @property
    def status(self) -> str:
        """The claim's status: under the law the paper prints, or its one column."""
        return self.cells[self.claim.columns[0]].status

    def to_json(self) -> dict[str, Any]:
        """Its entry in ``claims.json``."""
        claim = self.claim
        return {
            "id": claim.id,
            "source": {
                "section": claim.source.section,
                "equation": claim.source.equation,
                "figure": claim.source.figure,
            },
            "statement": claim.statement,
            "checks": list(claim.checks),
            "space": {
                "scenarios": list(claim.space.scenarios),
                "laws": list(claim.space.laws),
                "designs": list(claim.space.designs),
                "kind": claim.space.kind,
            },
            "derivation": claim.derivation,
            "status": self.status,
            "columns": {
                column: {
                    "status": cell.status,
                    "confidence": cell.confidence,
                    "evidence": [e.to_json() for e in cell.evidence],
                }
                for column, cell in self.cells.items()
            },
        }


def lemma_status(premise: list[str], conclusion: str) -> str:
    """Lemma 1's status on one search, from its premise's and its conclusion's statuses.

    Lemma 1 says: *if* (10) ``V_dot <= 0`` holds while ``xi`` is in ``Z``, *then* ``xi`` stays in
    ``Z``. In the closed loop ``V`` is ``V2``; the premise is what ``lyapunov`` (32) and
    ``bounded`` (the parts of ``V2`` stay below ``V2(0)``) check, the conclusion is ``barrier``.
    The lemma is refuted only by a violated conclusion where its premise holds. Where the
    premise is violated, it asserts nothing (``premise fails``); where the premise is itself
    undecided, so is the lemma (the premise's status).
    """
    if "violated" in premise:
        return "premise fails"
    decided = worst(premise)
    if decided not in ("holds", "spurious-only"):
        return decided
    return conclusion


def _finite(value: Any) -> float | None:
    """``value`` as it goes into ``claims.json``: a float, or ``None`` unless a finite number."""
    return float(value) if isinstance(value, int | float) and math.isfinite(value) else None
