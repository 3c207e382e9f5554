"""The claims registry: every claim's status per law, derived from its evidence, never typed in.

:func:`build_registry` derives it, for each adaptation law, from four kinds of evidence, each
read by :mod:`._evidence` (the proofs by :mod:`._proved`):

- the searches' ``summary.json`` files (the harness's properties, searched around a base
  scenario under one law and design);
- proofs (:mod:`._proved`, ``proof:...``): Properties 1-3, Lemma 1's premises per design and
  the proof's pointwise steps, each ``proved`` on a stated region or refuted at a certified
  point; a cell whose proofs all go through, and whose sampled checks hold, is ``proved``;
- named numerical checks: Properties 1-3 of Section II over the workspace of each paper region
  (:mod:`verification.properties`: ``property_1``, ``property_2``, ``property_3``), the steps
  of the proof at the states of the paper's own runs (``run:(19)`` ...), and the paper's own
  runs checked against what its figures show (``run:<property>``, ``run:tracking``);
- ``feasible-set.json`` for the headline claim (an enlarged set of feasible initial positions).

A claim about the paper's design is judged under the law the paper prints, (28) ``paper``: its
``status`` is that column's, and the ``sign-corrected`` column shows what the corrected law gives.
Claims that do not depend on the law (Properties 1-3, the headline) have one column,
:data:`ANY_LAW`. Searches whose base scenario had a torque limit (``check --torque-limit``, a
campaign's ``torque_limits``) make a column group per limit, ``paper, tau_max 5 N m``, for the
claims that have law columns: Theorem 1 assumes an ideal actuator, so those columns say what is
observed with real ones, and their evidence never enters the unlimited columns.

``claims.json`` (written by :func:`verification.outputs.write_claims` beside ``claims.md``)::

    {"laws": ["paper", "sign-corrected"], ("torque_limits": [[N, N], ...],)
     "statuses": {status: meaning},
     "claims": [{"id", "source": {"section", "equation", "figure"}, "statement", "checks",
                 "space": {"scenarios", "laws", "designs", "kind"}, "derivation", "status",
                 "columns": {column: {"status", "evidence": [
                     {"check", "scenario", "law", "design", "status", "detail", "summary",
                      "counterexample", "min_margin", "iid", "counts",
                      ("torque_limit")}]}}}],
     "gallery": [{"json", "picture", "scenario", "law", "design", "property", "outcome",
                  "kind", "what_happened", "time"}]}

Paths (``summary``, ``counterexample``, ``json``, ``picture``) are relative to the folder of
``claims.json``; ``status`` is the first column's (the printed law's, or :data:`ANY_LAW`'s).
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from verification.claims._evidence import Search, _numerical, _searched, headline, read_searches
from verification.claims._model import (
    CLAIM_STATUSES,
    JUDGED_LAWS,
    Claim,
    ClaimCell,
    ClaimStatus,
    Evidence,
    Source,
    Space,
    TorqueLimit,
    column_label,
    lemma_status,
    worst,
)
from verification.claims._paper import _BOTH, PAPER_CLAIMS
from verification.claims._proved import PROOF_CHECKS, proof_evidence
from verification.properties import WORKSPACE_CHECKS
from verification.search import PAPER_DESIGN


@dataclass(frozen=True)
class Registry:
    """Every claim with its statuses, and the searches they were derived from."""

    claims: tuple[ClaimStatus, ...]
    searches: tuple[Search, ...] = field(default=())
    #: The torque limits some search had, each a column group beside the unlimited columns.
    limits: tuple[tuple[float, float], ...] = ()

    def by_id(self) -> dict[str, ClaimStatus]:
        """The claims by id."""
        return {c.claim.id: c for c in self.claims}

    def to_json(self) -> dict[str, Any]:
        """The ``claims.json`` content (without the gallery, which the report adds)."""
        limits = {"torque_limits": [list(v) for v in self.limits]} if self.limits else {}
        return {
            "laws": list(JUDGED_LAWS),
            **limits,
            "statuses": CLAIM_STATUSES,
            "claims": [c.to_json() for c in self.claims],
        }


def columns_of(
    claim: Claim, limits: Iterable[tuple[float, float]]
) -> list[tuple[str, str, TorqueLimit]]:
    """A claim's columns as ``(label, law, torque limit)``: one per law, then one per law and
    limit of ``limits``.

    A claim that does not depend on the law (the plant's properties, the headline's
    guarantee for an ideal actuator) has no column under a limit.
    """
    out: list[tuple[str, str, TorqueLimit]] = [(c, c, None) for c in claim.columns]
    if claim.space.laws and claim.derivation != "headline":
        out += [(column_label(law, v), law, v) for v in limits for law in claim.space.laws]
    return out


def _cell(
    claim: Claim,
    law: str,
    limit: TorqueLimit,
    searches: list[Search],
    feasible: Path | None,
    base: Path,
) -> ClaimCell:
    if claim.derivation == "headline":
        evidence = headline(claim, feasible, base)
        return ClaimCell(worst(e.status for e in evidence), tuple(evidence))
    evidence = []
    for check in claim.checks:
        if check in PROOF_CHECKS:
            # The proofs are of the theorem's ideal actuators: no evidence under a limit.
            evidence += proof_evidence(claim, check, law) if limit is None else []
        elif check in WORKSPACE_CHECKS or check.startswith("run:"):
            evidence += _numerical(claim, check, law, limit)
        else:
            evidence += _searched(claim, check, law, searches, base, limit)
    if claim.derivation == "lemma":
        per_scenario = []
        for scenario in claim.space.scenarios:
            mine = [e for e in evidence if e.scenario == scenario]
            premise = [e.status for e in mine if e.check in ("lyapunov", "bounded")]
            conclusion = worst(e.status for e in mine if e.check == "barrier")
            per_scenario.append(lemma_status(premise, conclusion))
        return ClaimCell(worst(per_scenario), tuple(evidence))
    return ClaimCell(proved_or_worst(evidence), tuple(evidence))


def proved_or_worst(evidence: list[Evidence]) -> str:
    """``proved`` where every proof among ``evidence`` went through and every other counted
    piece holds; else the worst status of the counted evidence (a refuted proof is
    ``violated``; one that did not go through does not count)."""
    found = worst(e.status for e in evidence if e.counts)
    proofs = [e for e in evidence if e.check.startswith("proof:")]
    rest = [e.status for e in evidence if e.counts and e not in proofs]
    if proofs and all(e.status == "proved" for e in proofs) and worst(rest) == "holds":
        return "proved"
    return found


def build_registry(
    check_folder: Path,
    base: Path,
    feasible_set: Path | None = None,
    claims: tuple[Claim, ...] = PAPER_CLAIMS,
) -> Registry:
    """Derive each claim's status from the summaries, numerical checks and feasible set.

    The summaries are those under ``check_folder``, the feasible set is ``feasible_set``.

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
    limits = sorted({s.torque_limit for s in searches if s.torque_limit is not None})
    statuses = tuple(
        ClaimStatus(
            claim,
            {
                label: _cell(claim, law, limit, searches, feasible_set, base)
                for label, law, limit in columns_of(claim, limits)
            },
        )
        for claim in claims
    )
    return Registry(statuses, tuple(searches), tuple(limits))


def requirement_claims(
    requirements: Iterable[Any], searches: Iterable[Search]
) -> tuple[Claim, ...]:
    """The claims a requirements file adds, each judged by the searches of its requirement.

    The claims are the file's tables with a ``claim``
    (:func:`verification.properties.stl.load_file`). Each is judged by the searches that checked
    its requirement, over the scenarios, laws and designs they covered (none yet: the paper's
    scenarios, laws and design, every cell ``not checked``).
    """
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
    """Where ``derived`` and a committed ``claims.json`` disagree, a line per claim and column.

    Each line names both statuses; a claim or column missing on either side counts too.
    """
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
    """A committed counterexample run again, on the fast path and by the independent re-check.

    ``violated`` is whether it is violated on the fast path again, ``outcome`` the outcome of the
    independent re-check (:func:`verification.rechecks.confirm`) on property ``name``.
    """

    name: str
    violated: bool
    outcome: str
    detail: str

    @property
    def confirmed(self) -> bool:
        """Whether the violation still stands: violated again, and confirmed again."""
        return self.violated and self.outcome == "confirmed"


def replay_evidence(path: Path) -> Replay:
    """Re-simulate the counterexample in ``path`` (its JSON), check its property, re-check it.

    This is as the search does it (:func:`verification.rechecks.replay`), for a claim's evidence.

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
