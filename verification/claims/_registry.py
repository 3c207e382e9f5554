"""Claims registry: every claim of the paper as data, with its status derived from evidence.

A :class:`Claim` names its source in the paper (section, equation, figure), states what it says,
lists the checks that test it and the scenario space they cover. Its status is never typed in:
:func:`build_registry` derives it, for each adaptation law, from three kinds of evidence:

- the searches' ``summary.json`` files (the harness's properties, searched around a base
  scenario under one law and design);
- named numerical checks: Properties 1-3 of Section II over the workspace of each paper region
  (:mod:`verification.properties`: ``property_1``, ``property_2``, ``property_3``), the steps of
  the proof at the states of the paper's own runs (``run:(19)`` ...), and the paper's own runs
  checked against what its figures show (``run:<property>``, ``run:tracking``);
- ``feasible-set.json`` for the headline claim (an enlarged set of feasible initial positions).

A claim about the paper's design is judged under the law the paper prints, (28) ``paper``: its
``status`` is that column's, and the ``sign-corrected`` column shows what the corrected law gives.
Claims that do not depend on the law (Properties 1-3, the headline) have one column,
:data:`ANY_LAW`.

``claims.json`` (written by :func:`verification.outputs._report.write_claims` beside ``claims.md``)::

    {"laws": ["paper", "sign-corrected"], "statuses": {status: meaning},
     "claims": [{"id", "source": {"section", "equation", "figure"}, "statement", "checks",
                 "space": {"scenarios", "laws", "designs", "kind"}, "derivation", "status",
                 "columns": {column: {"status", "evidence": [
                     {"check", "scenario", "law", "design", "status", "detail", "summary",
                      "counterexample", "min_margin", "iid", "counts"}]}}}],
     "gallery": [{"json", "picture", "scenario", "law", "design", "property", "outcome",
                  "kind", "what_happened", "time"}]}

Paths (``summary``, ``counterexample``, ``json``, ``picture``) are relative to the folder of
``claims.json``; ``status`` is the first column's (the printed law's, or :data:`ANY_LAW`'s).
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Iterable
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from controller import SCENARIOS, Scenario
from verification import catalog
from verification.catalog import PROPERTIES
from verification.properties import (
    WORKSPACE_CHECKS,
    WORKSPACE_DRAWS,
    NumericalResult,
    random_workspace,
    workspace,
)
from verification.scenarios import SampledStates
from verification.search import PAPER_DESIGN, Summary

if TYPE_CHECKING:
    from verification.simulation import Trace

Array = NDArray[np.float64]

#: The laws a claim is judged under: the printed law (28) first, then the sign-corrected one.
JUDGED_LAWS = ("paper", "sign-corrected")
#: The one column of a claim that does not depend on the adaptation law.
ANY_LAW = "any law"
#: The design the headline claim compares the paper's with (constant limits, refs [11]-[12]).
CONSTANT_BARRIER = "constant-barrier"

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


# -- the claims ----------------------------------------------------------------------------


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


_BOTH = ("paper-static", "paper-dynamic")
_STATIC, _DYNAMIC = ("paper-static",), ("paper-dynamic",)

#: Every claim of the paper, in the paper's order.
PAPER_CLAIMS: tuple[Claim, ...] = (
    Claim(
        "property-1",
        Source("Section II", "Property 1, eq. (4)"),
        "the task-space inertia Mx = J^-T M J^-1 is symmetric positive definite",
        ("property-1",),
        Space(_BOTH, laws=(), kind="workspace"),
    ),
    Claim(
        "property-2",
        Source("Section II", "Property 2, eq. (4)"),
        "Mx_dot - 2 Cx is skew-symmetric",
        ("property-2",),
        Space(_BOTH, laws=(), kind="workspace"),
    ),
    Claim(
        "property-3",
        Source("Section II", "Property 3, eq. (5)"),
        "Mx phi1 + Cx phi2 (+ Gx + Fx, zero here) = psi(phi1, phi2, x, xdot) theta for any "
        "phi1, phi2",
        ("property-3",),
        Space(_BOTH, laws=(), kind="workspace"),
    ),
    Claim(
        "lemma-1",
        Source("Section II", "Lemma 1, eqs. (7)-(10)"),
        "if V_dot <= 0 (10) while xi is in Z and xi(0) is in Z, then xi(t) stays in Z",
        ("lyapunov", "bounded", "barrier"),
        Space(_BOTH),
        derivation="lemma",
    ),
    Claim(
        "eq-19",
        Source("Section III", "eq. (19)"),
        "the time derivative of V1 is (19)",
        ("proof_steps", "run:(19)"),
        Space(_BOTH),
        step="(19)",
    ),
    Claim(
        "alpha-c1",
        Source("Section III", "eq. (20)"),
        "alpha_i and d alpha_i / d z_i are continuous at z_i = 0, so alpha is C1",
        ("alpha_c1",),
        Space(_BOTH),
    ),
    Claim(
        "eq-21",
        Source("Section III", "eq. (21)"),
        "sqrt((ka_dot/ka)^2 + (kb_dot/kb)^2 + lambda) + p kb_dot/kb + (1-p) ka_dot/ka >= 0, so "
        "the last term of (20) dominates -z k_dot/k in (19)",
        ("proof_steps", "run:(21)"),
        Space(_BOTH),
        step="(21)",
    ),
    Claim(
        "eq-22",
        Source("Section III", "eq. (22)"),
        "with alpha of (20), V1_dot <= -sum kz xi^4 / (1 - xi^2) + the coupling term in v",
        ("proof_steps", "run:(22)"),
        Space(_BOTH),
        step="(22)",
    ),
    Claim(
        "eq-27",
        Source("Section III", "eq. (27)"),
        "V2_dot = v^T (-psi(alpha_dot, alpha, x, xdot) theta + f) + theta_tilde^T Gamma^-1 "
        "theta_hat_dot + V1_dot",
        ("proof_steps", "run:(27)"),
        Space(_BOTH),
        step="(27)",
    ),
    Claim(
        "eq-32",
        Source("Section III", "eq. (32)"),
        "under (28)-(31), V2_dot <= -rho - v^T Kv v: V2 never increases",
        ("lyapunov", "proof_steps", "run:(32)"),
        Space(_BOTH),
        step="(32)",
    ),
    Claim(
        "theorem-1-i",
        Source("Section III", "Theorem 1 (i), eq. (34)"),
        "from (33), -ka_i(t) < z_i(t) < kb_i(t) for all t > 0",
        ("barrier",),
        Space(_BOTH),
    ),
    Claim(
        "theorem-1-ii",
        Source("Section III", "Theorem 1 (ii)"),
        "from (33), |x_i(t)| < kc_i(t) for all t > 0: the constraint is never violated",
        ("constraint",),
        Space(_BOTH),
    ),
    Claim(
        "theorem-1-iii",
        Source("Section III", "Theorem 1 (iii)"),
        "all closed-loop signals are bounded (V2(t) <= V2(0))",
        ("bounded",),
        Space(_BOTH),
    ),
    Claim(
        "theorem-1-iv",
        Source("Section III", "Theorem 1 (iv)"),
        "z(t) -> 0 as t -> infinity: x(t) -> xd(t)",
        ("convergence",),
        Space(_BOTH),
    ),
    Claim(
        "figure-1",
        Source("Section IV-A", "", "Fig. 1"),
        "starting from the origin, the end-effector always remains in the static rectangular "
        "region",
        ("run:constraint", "run:region"),
        Space(_STATIC, kind="run"),
    ),
    Claim(
        "figure-1-tracking",
        Source("Section IV-A", "", "Fig. 1"),
        "starting from the origin, the end-effector tracks the circle (40)",
        ("run:tracking",),
        Space(_STATIC, kind="run"),
    ),
    Claim(
        "figure-2",
        Source("Section IV-A", "", "Fig. 2"),
        "|x1(t)| < 0.15 and |x2(t)| < 0.15 for all t > 0",
        ("run:constraint",),
        Space(_STATIC, kind="run"),
    ),
    Claim(
        "figure-3",
        Source("Section IV-A", "", "Fig. 3"),
        "the tracking errors never transgress the barriers -ka_i < z_i < kb_i",
        ("run:barrier",),
        Space(_STATIC, kind="run"),
    ),
    Claim(
        "figure-3-tracking",
        Source("Section IV-A", "", "Fig. 3"),
        "the tracking errors converge to zero",
        ("run:tracking",),
        Space(_STATIC, kind="run"),
    ),
    Claim(
        "figure-4",
        Source("Section IV-A", "", "Fig. 4"),
        "the parameter estimates theta_hat and the input torque tau are bounded",
        ("run:signals",),
        Space(_STATIC, kind="run"),
    ),
    Claim(
        "section-iv-a-region",
        Source("Section IV-A", "Section V"),
        "the end-effector never transgresses the rectangular region, despite the transients of "
        "online parameter estimation",
        ("constraint", "region"),
        Space(_STATIC),
    ),
    Claim(
        "figure-5",
        Source("Section IV-B", "eq. (41)", "Fig. 5"),
        "the end-effector stays within the elliptic region",
        ("run:region",),
        Space(_DYNAMIC, kind="run"),
    ),
    Claim(
        "figure-5-tracking",
        Source("Section IV-B", "eq. (41)", "Fig. 5"),
        "the end-effector converges to the desired trajectory",
        ("run:tracking",),
        Space(_DYNAMIC, kind="run"),
    ),
    Claim(
        "figure-6",
        Source("Section IV-B", "eq. (41)", "Fig. 6"),
        "the tracking errors under the dynamic constraints stay between the barriers",
        ("run:barrier",),
        Space(_DYNAMIC, kind="run"),
    ),
    Claim(
        "figure-6-tracking",
        Source("Section IV-B", "eq. (41)", "Fig. 6"),
        "the tracking errors under the dynamic constraints converge",
        ("run:tracking",),
        Space(_DYNAMIC, kind="run"),
    ),
    Claim(
        "section-iv-b-region",
        Source("Section IV-B", "eq. (41), Section V"),
        "the end-effector stays within the elliptic region, withstanding any perturbing effects "
        "of online parameter adaptation",
        ("constraint", "region"),
        Space(_DYNAMIC),
    ),
    Claim(
        "headline",
        Source("Abstract", "Sections I, IV-A and V"),
        "letting the asymmetric barrier limits vary with the desired trajectory, instead of fixing "
        "them from a worst-case constant bound, significantly enlarges the set of feasible "
        "initial positions",
        ("feasible-set",),
        Space(_BOTH, laws=(), designs=(PAPER_DESIGN, CONSTANT_BARRIER), kind="feasible set"),
        derivation="headline",
    ),
)


# -- evidence ------------------------------------------------------------------------------


@dataclass(frozen=True)
class Evidence:
    """One piece of evidence for one column of a claim.

    ``check`` is a property or numerical check; ``summary`` and ``counterexample`` are paths
    relative to the folder of the registry's JSON file (``None`` for numerical checks);
    ``counts`` is false when it is shown but does not bear on the claim (a ``proof_steps``
    violation at another step than the claim's); ``iid`` is a summary's i.i.d. campaign figure
    ``{"n", "violations", "upper_95"}``, when it has one.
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

    def to_json(self) -> dict[str, Any]:
        """Its entry in ``claims.json``."""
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
        deterministic: checked on the runs themselves, under two integrators.
        """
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

    def _drawn(self) -> tuple[list[Evidence], list[Evidence]]:
        """The evidence a ``holds`` counts, and those of it (and of other proof steps) with an
        i.i.d. figure."""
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
        among its searches ("870 of 1,982"), or "confirmed". Other statuses: nothing.
        """
        if self.status == "violated":
            seen = [
                e.iid
                for e in self.evidence
                if e.status == "violated" and isinstance(e.iid, dict) and e.iid.get("n")
            ]
            if not seen:
                return "confirmed"
            most = max(seen, key=lambda f: f["violations"] / f["n"])
            return f"{most['violations']:,} of {most['n']:,}"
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


@dataclass(frozen=True)
class Search:
    """One ``summary.json``, read: its folder and its typed content."""

    folder: Path
    summary: Summary

    @property
    def scenario(self) -> str:
        return self.summary.scenario

    @property
    def law(self) -> str:
        return self.summary.law

    @property
    def design(self) -> str:
        """The summary's ``design``; summaries written before designs existed are the paper's."""
        return self.summary.design


def read_summary(path: Path) -> Summary:
    """A ``summary.json``, checked for the fields the registry and the tables read.

    Raises
    ------
    ValueError
        Naming the file and what is wrong with it (a :class:`SummaryError`).
    """
    return Summary.read(path)


def read_searches(check_folder: Path) -> list[Search]:
    """Every ``*/summary.json`` under ``check_folder``, read and checked.

    Raises
    ------
    FileNotFoundError
        If there is none.
    ValueError
        If one is not a summary.
    """
    found = sorted(check_folder.glob("*/summary.json"))
    if not found:
        raise FileNotFoundError(f"no */summary.json under {check_folder}")
    return [Search(path.parent, read_summary(path)) for path in found]


def relative(target: Path, start: Path) -> str:
    """``target`` as a POSIX path relative to the folder ``start``."""
    return Path(os.path.relpath(target.resolve(), start.resolve())).as_posix()


def _searched(
    claim: Claim, name: str, law: str, searches: list[Search], base: Path
) -> list[Evidence]:
    """The summaries' evidence on property ``name`` for ``claim`` under ``law``.

    A scenario of the claim's space that no summary covers is ``not measured``.
    """
    out = []
    for scenario in claim.space.scenarios:
        covering = [
            s
            for s in searches
            if s.scenario == scenario
            and s.law == law
            and s.design in claim.space.designs
            and name in s.summary.properties
        ]
        if not covering:
            out.append(Evidence(name, scenario, law, PAPER_DESIGN, "not measured", "no summary"))
        for search in covering:
            entry = search.summary.properties[name]
            status = entry.status
            if status not in _ORDER:
                raise ValueError(
                    f"{search.folder / 'summary.json'}: unknown status {status!r} of {name}"
                )
            json_name = entry.counterexample
            detail = entry.detail
            counts = True
            iid: Any = entry.iid
            # A claim about one step of the proof reads the i.i.d. figure of that step, when the
            # phase counted the steps apart.
            own: Any = None
            if claim.step and name == "proof_steps" and isinstance(iid, dict):
                own = iid.get("steps", {}).get(claim.step)
            if claim.step and name == "proof_steps" and status == "violated":
                counts = detail.startswith(claim.step)
                if not counts and isinstance(own, dict) and own.get("violations"):
                    # Seen at this step by the i.i.d. draws, confirmed only at another one.
                    counts, status = True, "unresolved"
                    detail = (
                        f"{own['violations']} i.i.d. draws violated {claim.step}, not re-checked "
                        f"(the counterexample is at another step): {detail}"
                    )
                elif not counts:
                    detail = f"violated at another step, says nothing on {claim.step}: {detail}"
            iid = own if isinstance(own, dict) else iid
            margin = entry.min_margin
            out.append(
                Evidence(
                    name,
                    scenario,
                    law,
                    search.design,
                    status,
                    detail,
                    relative(search.folder / "summary.json", base),
                    relative(search.folder / json_name, base) if json_name else None,
                    _finite(margin),
                    dict(iid) if isinstance(iid, dict) else None,
                    counts,
                )
            )
    return out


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


# -- numerical checks ----------------------------------------------------------------------

#: The numerical checks a claim may name, and what each computes. ``run:<property>`` takes any
#: trace property of :data:`verification.properties._checks.TRACE_PROPERTIES`.
NUMERICAL_CHECKS = {
    "property-1": "Mx symmetric, equal to (J M^-1 J^T)^-1 and positive definite, within "
    "rounding, at a grid of states of the region (positions x velocities) and at 10,000 i.i.d. "
    "states (positions uniform on the region's box, velocities uniform on [-1, 1]^2 m/s)",
    "property-2": "Mx_dot (central differences along the motion) - 2 Cx skew-symmetric, at the "
    "same states",
    "property-3": "Mx phi1 + Cx phi2 = psi(phi1, phi2, x, xdot) theta for random phi1, phi2, "
    "theta, at the same states",
    "run:<property>": "that trace property on the base scenario's own run, integrated by the "
    "fast path and by DOP853 at rtol 1e-10 (unresolved if they disagree)",
    "run:tracking": "not testable: the envelopes of |z_i| over the last two periods of the "
    "reference, which fall for loops that do not converge too; violated if the run ended early",
    "run:signals": "the run completes with theta_hat and tau finite at every step",
    "run:(19) ... run:(32)": "that step of the proof at 120 states of the base scenario's run, "
    "against finite differences",
    "feasible-set": "guaranteed area of the paper's design over that of the constant-barrier "
    "design, from feasible-set.json",
}

#: Samples of a paper run at which the proof's steps are checked (evenly spread over it).
RUN_SAMPLES = 120


@cache
def paper_run(scenario: str, law: str, independent: bool = False) -> Trace:
    """The base scenario's own run under ``law``: on the fast path, or with ``independent`` by
    DOP853 at the confirming tolerances (:func:`verification.rechecks._counterexample.confirming_trace`)."""
    from verification.rechecks import confirming_trace
    from verification.simulation import simulate

    base = SCENARIOS[scenario].make(law=law)
    return confirming_trace(base) if independent else simulate(base)


def tracking(trace: Trace) -> NumericalResult:
    """ "The tracking error converges" (Figs. 1, 3, 5, 6) on the paper's run: ``not testable``,
    with the figures that show why.

    The finite-horizon consequence within reach, ``max |z_i|`` over the last period of the
    reference below that over the period before, does not tell converging loops from others:
    at 30 s it holds for loops that do not converge (frozen adaptation, no feed-forward, the
    printed law: ratios 0.22-0.54), and at 60 s the corrected law passes it by 0.3 %, since its
    error decays on the timescale of its adaptation (see :func:`verification.properties._checks.
    convergence`, which says the same of Theorem 1 (iv)). A check that holds for loops that
    break the claim decides nothing, so the run's envelopes are reported and the claim is
    ``not testable``. A run that ended early, which shows the error not converging, is
    ``violated``; one shorter than two periods is refused.
    """
    period = 2 * math.pi / trace.scenario.reference.max_rate()
    horizon = trace.scenario.horizon
    if horizon < 2 * period:
        raise ValueError(
            f"a run of {horizon:.4g} s is shorter than two periods ({2 * period:.4g} s)"
        )
    if not trace.status.completed:
        return NumericalResult("violated", -1.0, f"the run ended early: {trace.status}")
    t, z = np.asarray(trace.t), np.abs(np.asarray(trace.z))
    last = z[t >= t[-1] - period].max(axis=0)
    before = z[(t >= t[-1] - 2 * period) & (t < t[-1] - period)].max(axis=0)
    detail = (
        f"max |z| over the last period {np.round(last * 1e3, 3).tolist()} mm, over the one "
        f"before {np.round(before * 1e3, 3).tolist()} mm (ratio "
        f"{np.round(last / before, 3).tolist()}); loops that do not converge show the same fall "
        "on this horizon"
    )
    return NumericalResult("not testable", 0.0, detail)


def signals(trace: Trace) -> NumericalResult:
    """``theta_hat`` and ``tau`` bounded on the run (Fig. 4): on a finite horizon, the run
    completed (it did not stop at the barrier or diverge) with both finite at every step."""
    theta_hat, tau = np.asarray(trace.theta_hat), np.asarray(trace.tau)
    finite = bool(np.all(np.isfinite(theta_hat)) and np.all(np.isfinite(tau)))
    ok = finite and trace.status.completed
    detail = (
        f"max |theta_hat| {np.round(np.max(np.abs(theta_hat), axis=0), 4).tolist()} kg, "
        f"max |tau| {np.round(np.max(np.abs(tau), axis=0), 4).tolist()} N m; run {trace.status}"
    )
    return NumericalResult("holds" if ok else "violated", 1.0 if ok else -1.0, detail)


def _on_run(what: str, trace: Trace) -> NumericalResult:
    """``tracking``, ``signals`` or a trace property's verdict on one run."""
    from verification import properties

    if what == "tracking":
        return tracking(trace)
    if what == "signals":
        return signals(trace)
    verdict = properties.check_trace(trace, (what,))[what]
    detail = f"{verdict.detail}: margin {verdict.margin:.3g}" + (
        f" at t = {verdict.time:.4g} s" if math.isfinite(verdict.time) else ""
    )
    return NumericalResult(verdict.status, verdict.margin, detail)


@cache
def numerical_check(check: str, scenario: str, law: str) -> NumericalResult:
    """A ``run:`` check on the base scenario's own run under ``law``.

    ``run:<trace property>`` is that property's verdict on the run; ``run:tracking`` is
    :func:`tracking`, ``run:signals`` :func:`signals`. These judge the run as integrated by the
    fast path and by DOP853 at the confirming tolerances; ``unresolved`` when the two disagree.
    ``run:(19)`` ... ``run:(32)`` are the margins of that step of the proof
    (:func:`verification.properties._checks.proof_margins`) at :data:`RUN_SAMPLES` states of the
    fast path's run. Computed once per process (it depends on no search).
    """
    from verification import properties
    from verification.rechecks import CONFIRM_RTOL

    what = check.removeprefix("run:")
    if what in ("tracking", "signals") or what in catalog.TRACE_PROPERTIES:
        # A statement about one run: the run is integrated twice, and both must agree.
        fast, dop853 = (_on_run(what, paper_run(scenario, law, i)) for i in (False, True))
        agreed = fast.status == dop853.status
        return NumericalResult(
            fast.status if agreed else "unresolved",
            min(fast.margin, dop853.margin),
            f"{fast.detail}; DOP853 rtol={CONFIRM_RTOL:g}: "
            + ("the same" if fast.detail == dop853.detail else dop853.detail)
            + ("" if agreed else f" ({dop853.status}: the integrators disagree)"),
        )
    trace = paper_run(scenario, law)
    picks = np.linspace(0, len(trace.t) - 1, RUN_SAMPLES).astype(int)
    y = np.column_stack((trace.q, trace.qdot, trace.theta_hat))[picks]
    states = SampledStates(np.asarray(trace.t)[picks], y)
    margins = properties.proof_margins(trace.scenario, states)
    if what not in margins:
        raise ValueError(f"unknown check {check!r}: no step {what} among {', '.join(margins)}")
    margin = margins[what]
    k = int(np.argmin(margin))
    status = "holds" if margin[k] >= 0 else "violated"
    detail = (
        f"{what} at {RUN_SAMPLES} states of the run; worst margin {margin[k]:.3g} "
        f"(units of its allowance) at t = {states.t[k]:.4g} s"
    )
    return NumericalResult(status, float(margin[k]), detail)


def _numerical(claim: Claim, check: str, column: str) -> list[Evidence]:
    out = []
    for scenario in claim.space.scenarios:
        if check in WORKSPACE_CHECKS:
            result = _workspace_check_of(check, scenario)
        else:
            result = numerical_check(check, scenario, column)
        out.append(
            Evidence(
                check,
                scenario,
                column,
                PAPER_DESIGN,
                result.status,
                result.detail,
                min_margin=_finite(result.margin),
                iid=result.iid,
            )
        )
    return out


@cache
def _workspace_check_of(check: str, scenario: str) -> NumericalResult:
    """:func:`workspace_check` on a named base scenario, once per process: a campaign rebuilds
    the registry as each cell ends, and these checks depend on no cell."""
    return workspace_check(check, SCENARIOS[scenario].make())


def workspace_check(
    check: str, scenario: Scenario, draws: int = WORKSPACE_DRAWS
) -> NumericalResult:
    """A workspace check on the grid of :func:`workspace` and on ``draws`` i.i.d. states of
    :func:`random_workspace`: ``violated`` if any state of either violates it; the i.i.d.
    states' count and Clopper-Pearson bound go into ``iid``."""
    from verification.iid import clopper_pearson_upper

    run = WORKSPACE_CHECKS[check]
    grid, drawn = run(workspace(scenario)), run(random_workspace(scenario, draws))
    assert drawn.margins is not None
    k = int(np.sum(drawn.margins < 0))
    figure = {"n": draws, "violations": k, "upper_95": clopper_pearson_upper(k, draws)}
    worst = grid if grid.margin <= drawn.margin else drawn
    status = "holds" if grid.status == drawn.status == "holds" else "violated"
    detail = f"grid: {grid.detail}; {draws:,} i.i.d. states: {k:,} violate it, worst {drawn.detail}"
    return NumericalResult(status, worst.margin, detail, None, figure)


def _areas(entry: Any) -> dict[str, dict[str, Any]]:
    """Per design, its entry of one scenario of ``feasible-set.json``."""
    if not isinstance(entry, dict):
        return {}
    return {k: v for k, v in entry.items() if isinstance(v, dict) and "guaranteed_area" in v}


def headline(claim: Claim, feasible_set: Path | None, base: Path) -> list[Evidence]:
    """The headline claim's evidence from ``feasible-set.json`` (``{"scenarios": {scenario:
    {design: {"guaranteed_area", "observed_area", ...}}}}``, areas in m^2, as
    ``verification.search._feasible`` writes it), or ``not measured`` without it.

    ``holds`` on a scenario when the paper's design's guaranteed area exceeds the
    constant-barrier design's; the detail gives both ratios, which say what "significantly"
    comes to. The ratios are computed here from the areas.

    Raises
    ------
    ValueError
        If the file is not JSON or lacks a scenario's areas.
    """
    if feasible_set is None or not feasible_set.is_file():
        return [
            Evidence(
                "feasible-set", s, ANY_LAW, PAPER_DESIGN, "not measured", "no feasible-set.json"
            )
            for s in claim.space.scenarios
        ]
    try:
        data = json.loads(feasible_set.read_text(encoding="utf-8"))
    except ValueError as error:
        raise ValueError(f"{feasible_set} is not JSON: {error}") from error
    scenarios = data.get("scenarios") if isinstance(data, dict) else None
    out = []
    for scenario in claim.space.scenarios:
        designs = _areas(scenarios.get(scenario) if isinstance(scenarios, dict) else None)
        if PAPER_DESIGN not in designs or CONSTANT_BARRIER not in designs:
            raise ValueError(
                f"{feasible_set}: no guaranteed_area of {PAPER_DESIGN} and {CONSTANT_BARRIER} "
                f"for {scenario}"
            )
        ours, theirs = designs[PAPER_DESIGN], designs[CONSTANT_BARRIER]
        ratios = {}
        for key in ("guaranteed_area", "observed_area"):
            a, b = ours.get(key), theirs.get(key)
            if isinstance(a, int | float) and isinstance(b, int | float):
                ratios[key] = a / b if b > 0 else math.inf
        ratio = ratios["guaranteed_area"]
        detail = ", ".join(
            f"{key.removesuffix('_area')} {ours[key]:.4g} m^2 vs {theirs[key]:.4g} m^2 "
            f"(ratio {value:.3g})"
            for key, value in ratios.items()
        )
        out.append(
            Evidence(
                "feasible-set",
                scenario,
                ANY_LAW,
                PAPER_DESIGN,
                "holds" if ratio > 1 else "violated",
                detail,
                summary=relative(feasible_set, base),
                min_margin=_finite(ratio - 1),
            )
        )
    return out


# -- the gallery ---------------------------------------------------------------------------


@dataclass(frozen=True)
class GalleryItem:
    """A counterexample a summary refers to, with its picture if one was rendered.

    ``json`` and ``picture`` are paths relative to the report's folder; ``picture`` is the PNG
    with the recording's stem beside it (``python -m verification pictures FOLDER``), ``None``
    when there is none. ``kind`` and ``what_happened`` are the counterexample JSON's (empty in
    JSON files written before they existed); ``time`` is ``None`` for state properties.
    """

    json: str
    picture: str | None
    scenario: str
    law: str
    design: str
    property: str
    outcome: str
    kind: str
    what_happened: str
    time: float | None

    def to_json(self) -> dict[str, Any]:
        """Its entry in ``claims.json``."""
        return dict(self.__dict__)


def _finite(value: Any) -> float | None:
    return float(value) if isinstance(value, int | float) and math.isfinite(value) else None


def gallery(searches: Iterable[Search], base: Path) -> list[GalleryItem]:
    """Every counterexample JSON the summaries refer to (each property's ``json`` and those of
    its ``checked`` re-checks), once each, in the summaries' order.

    Raises
    ------
    ValueError
        If a referenced JSON file exists but is not a counterexample.
    """
    items, seen = [], set()
    for search in searches:
        for name, entry in search.summary.properties.items():
            for file in entry.files:
                if (search.folder / file) in seen:
                    continue
                path = search.folder / file
                seen.add(path)
                record: dict[str, Any] = {}
                if path.is_file():
                    try:
                        record = json.loads(path.read_text(encoding="utf-8"))
                    except ValueError as error:
                        raise ValueError(f"{path} is not a counterexample: {error}") from error
                    if not isinstance(record, dict):
                        raise ValueError(f"{path} is not a counterexample: not a JSON object")
                recording = record.get("recording")
                shown = path.parent / recording if isinstance(recording, str) else path
                picture = shown.with_suffix(".png")
                items.append(
                    GalleryItem(
                        json=relative(path, base),
                        picture=relative(picture, base) if picture.is_file() else None,
                        scenario=search.scenario,
                        law=search.law,
                        design=search.design,
                        property=str(record.get("property", name)),
                        outcome=str(record.get("outcome", "missing file" if not record else "")),
                        kind=str(record.get("kind", "")),
                        what_happened=str(record.get("what_happened", "")),
                        time=_finite(record.get("time")),
                    )
                )
    return items


# -- the registry --------------------------------------------------------------------------


@dataclass(frozen=True)
class Registry:
    """Every claim with its statuses, and the searches they were derived from."""

    claims: tuple[ClaimStatus, ...]
    searches: tuple[Search, ...] = field(default=())

    def by_id(self) -> dict[str, ClaimStatus]:
        """The claims by id."""
        return {c.claim.id: c for c in self.claims}

    def to_json(self) -> dict[str, Any]:
        """The ``claims.json`` content (without the gallery, which the report adds)."""
        return {
            "laws": list(JUDGED_LAWS),
            "statuses": CLAIM_STATUSES,
            "claims": [c.to_json() for c in self.claims],
        }


def _cell(
    claim: Claim, column: str, searches: list[Search], feasible: Path | None, base: Path
) -> ClaimCell:
    if claim.derivation == "headline":
        evidence = headline(claim, feasible, base)
        return ClaimCell(worst(e.status for e in evidence), tuple(evidence))
    evidence = []
    for check in claim.checks:
        if check in WORKSPACE_CHECKS or check.startswith("run:"):
            evidence += _numerical(claim, check, column)
        else:
            evidence += _searched(claim, check, column, searches, base)
    if claim.derivation == "lemma":
        per_scenario = []
        for scenario in claim.space.scenarios:
            mine = [e for e in evidence if e.scenario == scenario]
            premise = [e.status for e in mine if e.check in ("lyapunov", "bounded")]
            conclusion = worst(e.status for e in mine if e.check == "barrier")
            per_scenario.append(lemma_status(premise, conclusion))
        return ClaimCell(worst(per_scenario), tuple(evidence))
    return ClaimCell(worst(e.status for e in evidence if e.counts), tuple(evidence))


def build_registry(
    check_folder: Path,
    base: Path,
    feasible_set: Path | None = None,
    claims: tuple[Claim, ...] = PAPER_CLAIMS,
) -> Registry:
    """Derive every claim's status from the summaries under ``check_folder``, the numerical
    checks and ``feasible_set``.

    Parameters
    ----------
    check_folder
        Folder holding ``<search>/summary.json``.
    base
        Folder the evidence's paths are relative to (that of the registry's JSON file).
    feasible_set
        ``feasible-set.json``, if any; missing or ``None``: the headline is ``not measured``.
    claims
        The claims to derive (all of the paper's by default).

    Raises
    ------
    FileNotFoundError
        If ``check_folder`` holds no summary.
    ValueError
        If a summary or ``feasible_set`` is malformed.
    """
    searches = read_searches(check_folder)
    statuses = tuple(
        ClaimStatus(
            claim,
            {
                column: _cell(claim, column, searches, feasible_set, base)
                for column in claim.columns
            },
        )
        for claim in claims
    )
    return Registry(statuses, tuple(searches))


def requirement_claims(
    requirements: Iterable[Any], searches: Iterable[Search]
) -> tuple[Claim, ...]:
    """The claims a requirements file adds (:func:`verification.properties.stl.load_file`: the tables
    with a ``claim``), each judged by the searches that checked its requirement: over the
    scenarios, laws and designs they covered (none yet: the paper's scenarios, laws and design,
    every cell ``not checked``)."""
    searched = list(searches)
    out = []
    for requirement in requirements:
        if not requirement.claim:
            continue
        mine = [s for s in searched if requirement.name in s.summary.properties]
        scenarios = tuple(dict.fromkeys(s.scenario for s in mine)) or _BOTH
        laws = tuple(dict.fromkeys(s.law for s in mine)) or JUDGED_LAWS
        designs = tuple(dict.fromkeys(s.design for s in mine)) or (PAPER_DESIGN,)
        out.append(
            Claim(
                requirement.name,
                Source(requirement.source, f"STL {requirement.formula}"),
                requirement.claim,
                (requirement.name,),
                Space(scenarios, laws=laws, designs=designs),
            )
        )
    return tuple(out)


def differences(committed: dict[str, Any], derived: Registry) -> list[str]:
    """Where ``derived`` disagrees with a committed ``claims.json``: one line per claim and
    column, naming both statuses; a claim or column missing on either side counts too."""
    rows = {c.get("id"): c for c in committed.get("claims", []) if isinstance(c, dict)}
    found = []
    for status in derived.claims:
        claim = status.claim.id
        entry = rows.pop(claim, None)
        if entry is None:
            found.append(f"claim {claim}: not in the committed registry")
            continue
        columns = entry.get("columns", {})
        for column, cell in status.cells.items():
            committed_cell = columns.get(column, {}) if isinstance(columns, dict) else {}
            for key, now in (("status", cell.status), ("confidence", cell.confidence)):
                was = committed_cell.get(key)
                if was != now:
                    found.append(
                        f"claim {claim}, column {column}: committed {key} {was!r}, "
                        f"re-derived {now!r}"
                    )
    found += [f"claim {claim}: committed but no longer in the registry" for claim in rows]
    return found


# -- replaying the evidence ----------------------------------------------------------------


@dataclass(frozen=True)
class Replay:
    """A committed counterexample run again: ``violated`` on the fast path, and the outcome of
    the independent re-check (:func:`verification.rechecks._counterexample.confirm`) on property ``name``."""

    name: str
    violated: bool
    outcome: str
    detail: str

    @property
    def confirmed(self) -> bool:
        """Whether the violation still stands: violated again, and confirmed again."""
        return self.violated and self.outcome == "confirmed"


def replay_evidence(path: Path) -> Replay:
    """Re-simulate the counterexample in ``path`` (its JSON), check its property and re-check
    it, as the search does (:func:`verification.rechecks._counterexample.replay`), for a claim's evidence.

    Raises
    ------
    ValueError
        If ``path`` is not a counterexample JSON (no property, scenario or states).
    """
    from verification import rechecks

    replayed = rechecks.replay(path)
    name, verdict, confirmation = replayed.name, replayed.verdict, replayed.confirmation
    return Replay(
        name,
        verdict.violated,
        confirmation.outcome,
        f"fast path: {verdict.status} (margin {verdict.margin:.3g}); re-check: "
        f"{confirmation.outcome} ({confirmation.method}, margin {confirmation.margin:.3g})",
    )
