"""Tests for verification/claims/, and the CI check of the committed claims registry.

The CI check re-derives every status of the committed ``reports/claims.json`` from whatever is
committed under ``reports/`` (never from statuses written here), on a small fixed budget:

- every status must be re-derived identically from the committed summaries, the recomputed
  numerical checks (Properties 1-3, the paper's own runs) and ``feasible-set.json``;
- a ``violated`` status is replayed from its committed counterexample JSON and must still be
  violated on the fast path and confirmed by the independent re-check;
- a ``holds`` status, and the sampled evidence of a ``proved`` one, gets a small search (3
  examples per property, a short horizon) that must not confirm a violation;
- a ``proved`` status is re-derived by running its proofs again: one that no longer goes
  through turns the cell back to its samples' status, which the first check reports.
"""

from __future__ import annotations

import dataclasses
import json
import os
import re
import shutil
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from helpers import REPORTS as COMMITTED_REPORTS

from controller import SCENARIOS, Gains, Robot, paper_static
from controller.designs import designs
from verification import claims
from verification.catalog import PROPERTIES
from verification.claims import (
    ANY_LAW,
    EXAMPLE_PLUGIN,
    JUDGED_LAWS,
    PAPER_CLAIMS,
    Claim,
    Evidence,
    Source,
    Space,
    build_registry,
    differences,
    lemma_status,
    worst,
)
from verification.claims import _evidence as claims_evidence
from verification.cli import main
from verification.search import PAPER_DESIGN

#: The committed reports; ``CLAIMS_REPORTS`` points the CI check at another copy of them.
REPORTS = Path(os.environ.get("CLAIMS_REPORTS", COMMITTED_REPORTS))
COMMITTED = REPORTS / "claims.json"
#: The committed searches: the cells of the claims campaign (``nox -s reports``).
CHECKS = REPORTS / "campaign" / "cells"
#: The small fixed budget of a ``holds`` status's search.
SMALL_EXAMPLES, SMALL_HORIZON = 3, 2.0


# -- the registry as data ------------------------------------------------------------------


def test_every_claim_has_a_unique_id_a_source_and_known_checks() -> None:
    ids = [c.id for c in PAPER_CLAIMS]
    assert len(ids) == len(set(ids))
    numerical = set(claims.WORKSPACE_CHECKS) | set(claims.PROOF_CHECKS) | {"feasible-set"}
    for claim in PAPER_CLAIMS:
        assert claim.source.section and claim.statement and claim.checks
        for check in claim.checks:
            assert check in PROPERTIES or check in numerical or check.startswith("run:"), check
        assert set(claim.space.scenarios) <= set(SCENARIOS)
        if any(c.startswith("proof:") for c in claim.checks):  # a sampled check stays beside
            assert any(not c.startswith("proof:") for c in claim.checks), claim.id


def test_the_papers_claims_are_all_there() -> None:
    sources = " ".join(str(c.source) for c in PAPER_CLAIMS)
    for part in ("Property 1", "Property 2", "Property 3", "Lemma 1", "eq. (20)", "eq. (21)"):
        assert part in sources
    for part in ("Theorem 1 (i)", "Theorem 1 (ii)", "Theorem 1 (iii)", "Theorem 1 (iv)"):
        assert part in sources
    assert {f"Fig. {n}" for n in range(1, 7)} <= {c.source.figure for c in PAPER_CLAIMS}
    region = [c for c in PAPER_CLAIMS if "region" in c.checks or "run:region" in c.checks]
    assert {"paper-static", "paper-dynamic"} <= {s for c in region for s in c.space.scenarios}
    assert any(c.derivation == "headline" for c in PAPER_CLAIMS)


def test_worst_orders_statuses_and_refuses_unknown_ones() -> None:
    assert worst(["holds", "violated", "unresolved"]) == "violated"
    assert worst(["proved", "holds"]) == "holds" and worst(["proved"]) == "proved"
    assert worst(["holds", "not testable"]) == "not testable"
    assert worst(["holds", "holds"]) == "holds"
    assert worst([]) == "not measured"
    with pytest.raises(ValueError, match="unknown status 'fine'"):
        worst(["holds", "fine"])


def test_lemma_1_is_refuted_only_where_its_premise_holds() -> None:
    assert lemma_status(["holds", "holds"], "violated") == "violated"
    assert lemma_status(["holds", "holds"], "holds") == "holds"
    assert lemma_status(["violated", "holds"], "violated") == "premise fails"
    assert lemma_status(["unresolved", "holds"], "violated") == "unresolved"


def test_a_space_refuses_an_unknown_kind() -> None:
    with pytest.raises(ValueError, match="unknown space kind 'everywhere'"):
        Space(("paper-static",), kind="everywhere")


# -- numerical checks: they hold for the paper's arm and fail for a broken one ------------


class _SkewlessCoriolis(Robot):
    """A Coriolis matrix with the same ``C qdot`` as (39) but ``Mdot - 2C`` not skew."""

    def coriolis_basis(self, q: np.ndarray, qdot: np.ndarray) -> np.ndarray:
        h = self.l1 * self.l2 * np.sin(q[..., 1])
        qd1, qd2 = qdot[..., 0], qdot[..., 1]
        rows = (np.stack((-2 * h * qd2, -h * qd2), -1), np.stack((h * qd1, np.zeros_like(h)), -1))
        return np.stack(rows, -2)


class _SwappedRegressor(Robot):
    def regressor(
        self, phi1: np.ndarray, phi2: np.ndarray, q: np.ndarray, qdot: np.ndarray
    ) -> np.ndarray:
        return super().regressor(phi1, phi2, q, qdot)[..., ::-1]


@pytest.fixture(scope="module")
def space() -> claims.Workspace:
    return claims.workspace(paper_static())


def test_properties_1_to_3_hold_for_the_arm_of_39(space: claims.Workspace) -> None:
    for name, check in claims.WORKSPACE_CHECKS.items():
        result = check(space)
        assert result.status == "holds", (name, result.detail)
        assert 0 < result.margin <= 1


def test_property_2_fails_for_a_coriolis_matrix_that_is_not_the_skew_one(
    space: claims.Workspace,
) -> None:
    wrong = dataclasses.replace(space, robot=_SkewlessCoriolis())
    assert np.allclose(  # the same forces: (1) cannot tell the two apart
        np.einsum("...ij,...j->...i", wrong.robot.coriolis(space.q, space.qdot), space.qdot),
        np.einsum("...ij,...j->...i", space.robot.coriolis(space.q, space.qdot), space.qdot),
    )
    assert claims.property_2(wrong).status == "violated"


def test_property_3_fails_for_a_wrong_regressor(space: claims.Workspace) -> None:
    assert claims.property_3(dataclasses.replace(space, robot=_SwappedRegressor())).status == (
        "violated"
    )


def test_property_1_fails_for_an_inertia_that_is_not_positive_definite(
    space: claims.Workspace,
) -> None:
    result = claims.property_1(dataclasses.replace(space, robot=Robot(m1=-1.4)))
    assert result.status == "violated" and "least eigenvalue -" in result.detail


def test_tracking_reports_the_envelopes_and_decides_nothing_it_cannot() -> None:
    """The envelope falls from one period to the next for a loop that does not converge (the
    adaptation frozen) as for the corrected law: such a check cannot be ``holds``."""
    from verification.simulation import simulate

    period = 4 * np.pi
    for law in ("sign-corrected", "mutant-adaptation-frozen"):
        trace = simulate(paper_static(law=law, horizon=30.0))
        t, z = trace.t, np.abs(trace.z)
        last = z[t >= t[-1] - period].max(axis=0)
        before = z[(t >= t[-1] - 2 * period) & (t < t[-1] - period)].max(axis=0)
        assert np.all(last < before), law  # the old check's "holds", for both
        result = claims.tracking(trace)
        assert result.status == "not testable", law
        assert f"{np.round(last * 1e3, 3).tolist()} mm" in result.detail
    ended = simulate(paper_static(gains=Gains(Kv=(1e-3, 1e-3)), horizon=30.0))
    assert claims.tracking(ended).status == "violated"
    with pytest.raises(ValueError, match="shorter than two periods"):
        claims.tracking(simulate(paper_static(law="sign-corrected", horizon=5.0)))


# -- proofs: proved above holds, a refuted proof is a violation --------------------------


def _proof_piece(check: str, status: str, counts: bool = True) -> Evidence:
    return Evidence(check, "paper-static", ANY_LAW, PAPER_DESIGN, status, counts=counts)


def test_a_cell_is_proved_only_where_every_proof_goes_through_and_the_samples_hold() -> None:
    proof, sampled = "proof:property-2", "property-2"
    assert (
        claims.proved_or_worst([_proof_piece(proof, "proved"), _proof_piece(sampled, "holds")])
        == "proved"
    )
    assert claims.proved_or_worst([_proof_piece(sampled, "holds")]) == "holds"
    not_through = _proof_piece(proof, "not measured", counts=False)
    assert (
        claims.proved_or_worst(
            [_proof_piece(proof, "proved"), not_through, _proof_piece(sampled, "holds")]
        )
        == "holds"
    )
    assert (
        claims.proved_or_worst([_proof_piece(proof, "violated"), _proof_piece(sampled, "holds")])
        == "violated"
    )
    assert (
        claims.proved_or_worst([_proof_piece(proof, "proved"), _proof_piece(sampled, "violated")])
        == "violated"
    )
    assert claims.proved_or_worst([_proof_piece(proof, "proved")]) == "proved"


def test_the_plant_properties_are_proved_with_region_method_and_time(tmp_path: Path) -> None:
    _write_summary(tmp_path / "a", "paper-static", "paper", {"barrier": {"status": "holds"}})
    picked = tuple(c for c in PAPER_CLAIMS if c.id in ("property-2", "lemma-1-premises"))
    by_id = build_registry(tmp_path, tmp_path, claims=picked).by_id()
    cell = by_id["property-2"].cells[ANY_LAW]
    assert cell.status == "proved" and cell.figure == "p ≤ 3.0e-4"
    assert cell.confidence == (
        "proved by proof:property-2 on the region each states; sampled beside it: 0 of 10,000; "
        "p ≤ 3.0e-4 (property-2 on paper-static, the weakest of 2)"
    )
    proof = next(e for e in cell.evidence if e.check == "proof:property-2")
    assert " on q1 in (-inf, inf)" in proof.detail and " s): " in proof.detail
    premises = by_id["lemma-1-premises"].cells[ANY_LAW]
    assert premises.status == "proved"
    shapes = [e for e in premises.evidence if e.check == "proof:lemma-1-premises"]
    assert [e.design for e in shapes] == list(by_id["lemma-1-premises"].claim.space.designs)
    assert all("xi in (-1.0, 1.0)" in e.detail for e in shapes if e.design != "quadratic")


# -- derivation from summaries, feasible-set.json, the report -----------------------------


def _write_summary(
    folder: Path, scenario: str, law: str, entries: dict[str, Any], **more: str
) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    summary = {
        **more,
        "scenario": scenario,
        "law": law,
        "seed": 0,
        "examples": 3,
        "seconds": 1.0,
        "properties": entries,
    }
    (folder / "summary.json").write_text(json.dumps(summary))


_BARRIER = Claim(
    "test-barrier", Source("Section III"), "xi stays in Z", ("barrier",), Space(("paper-static",))
)


def test_a_claim_is_violated_under_the_law_that_has_a_confirmed_counterexample(
    tmp_path: Path,
) -> None:
    _write_summary(
        tmp_path / "a",
        "paper-static",
        "paper",
        {"barrier": {"status": "violated", "json": "barrier-1.json", "min_margin": -1.0}},
    )
    _write_summary(
        tmp_path / "b", "paper-static", "sign-corrected", {"barrier": {"status": "holds"}}
    )
    _write_summary(
        tmp_path / "c",
        "paper-static",
        "sign-corrected",
        {"barrier": {"status": "violated"}},
        design="quadratic",
    )
    status = build_registry(tmp_path, tmp_path, claims=(_BARRIER,)).claims[0]
    assert status.status == "violated"  # the printed law's column
    assert status.cells["paper"].evidence[0].counterexample == "a/barrier-1.json"
    # Another design's summary does not bear on the paper's design.
    assert status.cells["sign-corrected"].status == "holds"


def test_a_search_under_a_torque_limit_has_its_own_column_and_never_the_theorems(
    tmp_path: Path,
) -> None:
    """Theorem 1 assumes an ideal actuator: a saturated search's violation says nothing about
    it, and must not turn the unlimited column; it is shown in its own column group."""
    _write_summary(
        tmp_path / "ideal", "paper-static", "sign-corrected", {"barrier": {"status": "holds"}}
    )
    limited = {"barrier": {"status": "violated", "json": "barrier-1.json", "min_margin": -1.0}}
    (tmp_path / "limited").mkdir()
    summary = {
        "scenario": "paper-static",
        "law": "sign-corrected",
        "seed": 0,
        "examples": 3,
        "seconds": 1.0,
        "properties": limited,
        "torque_limit": [5.0, 5.0],
    }
    (tmp_path / "limited" / "summary.json").write_text(json.dumps(summary))
    registry = build_registry(tmp_path, tmp_path, claims=(_BARRIER,))
    status = registry.claims[0]
    assert registry.limits == ((5.0, 5.0),)
    assert status.cells["sign-corrected"].status == "holds"
    under = status.cells["sign-corrected, tau_max 5 N m"]
    assert under.status == "violated"
    assert under.evidence[0].counterexample == "limited/barrier-1.json"
    assert under.evidence[0].to_json()["torque_limit"] == [5.0, 5.0]
    # The printed law has no search under the limit: that column is not measured.
    assert status.cells["paper, tau_max 5 N m"].status == "not measured"
    assert "torque_limit" not in status.cells["sign-corrected"].evidence[0].to_json()
    # A malformed limit is refused with the file named.
    summary["torque_limit"] = [5.0]
    (tmp_path / "limited" / "summary.json").write_text(json.dumps(summary))
    with pytest.raises(ValueError, match="torque_limit"):
        build_registry(tmp_path, tmp_path, claims=(_BARRIER,))


def test_a_scenario_no_summary_covers_is_not_measured(tmp_path: Path) -> None:
    _write_summary(tmp_path / "a", "paper-dynamic", "paper", {"barrier": {"status": "holds"}})
    status = build_registry(tmp_path, tmp_path, claims=(_BARRIER,)).claims[0]
    assert status.status == "not measured"


def test_a_proof_steps_violation_counts_only_for_the_step_it_names(tmp_path: Path) -> None:
    entry = {"status": "violated", "detail": "(32) at sample 0 (t = 0): excess 1", "json": "p.json"}
    _write_summary(tmp_path / "a", "paper-static", "paper", {"proof_steps": entry})
    picked = tuple(
        dataclasses.replace(c, space=Space(("paper-static",)), checks=("proof_steps",))
        for c in PAPER_CLAIMS
        if c.id in ("eq-19", "eq-32")
    )
    by_id = build_registry(tmp_path, tmp_path, claims=picked).by_id()
    assert by_id["eq-32"].cells["paper"].status == "violated"
    assert by_id["eq-19"].cells["paper"].status == "not measured"
    assert not by_id["eq-19"].cells["paper"].evidence[0].counts


def _feasible(tmp_path: Path, ours: float, theirs: float) -> Path:
    """A ``feasible-set.json`` as ``verification.search._feasible`` writes it: designs by
    scenario."""
    entry = {
        "tv-asymmetric-blf": {"guaranteed_area": ours, "observed_area": ours},
        "constant-barrier": {"guaranteed_area": theirs, "observed_area": theirs},
    }
    path = tmp_path / "feasible-set.json"
    path.write_text(json.dumps({"scenarios": {"paper-static": entry, "paper-dynamic": entry}}))
    return path


def test_the_headline_claim_reads_feasible_set_json(tmp_path: Path) -> None:
    headline = next(c for c in PAPER_CLAIMS if c.derivation == "headline")
    _write_summary(tmp_path / "a", "paper-static", "paper", {"barrier": {"status": "holds"}})

    def status(feasible: Path | None) -> claims.ClaimStatus:
        return build_registry(tmp_path, tmp_path, feasible, claims=(headline,)).claims[0]

    assert status(None).status == "not measured"
    enlarged = status(_feasible(tmp_path, 0.06, 0.02))
    assert enlarged.status == "holds" and "ratio 3" in enlarged.cells[ANY_LAW].evidence[0].detail
    assert status(_feasible(tmp_path, 0.01, 0.02)).status == "violated"
    (tmp_path / "feasible-set.json").write_text('{"scenarios": {}}')
    with pytest.raises(ValueError, match="no guaranteed_area"):
        status(tmp_path / "feasible-set.json")


def test_the_report_has_the_registry_the_iid_figure_and_the_gallery(tmp_path: Path) -> None:
    checks = tmp_path / "checks"
    iid = {"n": 2000, "violations": 0, "upper_95": 1.4967e-3}
    _write_summary(
        checks / "a",
        "paper-static",
        "paper",
        {
            "barrier": {"status": "holds", "min_margin": 0.5, "iid": iid},
            "region": {
                "status": "violated",
                "json": "region-1.json",
                "time": 0.04,
                "checked": [{"json": "region-1.json"}, {"json": "region-2.json"}],
            },
        },
    )
    record = {"property": "region", "outcome": "confirmed", "kind": "crossed", "time": 0.04}
    record |= {"what_happened": "an accepted step lies past the bound", "recording": "region-1.rrd"}
    (checks / "a" / "region-1.json").write_text(json.dumps(record))
    (checks / "a" / "region-1.png").write_bytes(b"\x89PNG")
    (checks / "a" / "region-2.json").write_text(json.dumps({**record, "recording": "region-2.rrd"}))
    out = tmp_path / "reports" / "claims.md"
    assert main(["claims", str(checks), "--out", str(out)]) == 0
    text = out.read_text()
    assert "0 of 2,000; p ≤ 1.5e-3" in text
    registry = json.loads(out.with_suffix(".json").read_text())
    assert [c["id"] for c in registry["claims"]] == [c.id for c in PAPER_CLAIMS]
    lines = text.splitlines()
    for claim in PAPER_CLAIMS:
        row = next(line for line in lines if line.startswith(f"| [{claim.id}](#{claim.id}) |"))
        assert row.split(" | ")[1] == (
            claim.source.figure or claim.source.equation or claim.source.section
        )
        detail = lines.index(f"### {claim.id}")
        assert lines[detail + 2].startswith(f"{claim.source}: {claim.statement}.")
    # The matrix opens the report and fits a laptop screen: one row per claim, each short
    # once rendered (links and emphasis drop their markup).
    glance = lines[lines.index("## At a glance") : lines.index("## Designs compared")]
    rows = [line for line in glance if line.startswith("| [")]
    assert len(rows) == len(PAPER_CLAIMS) and len(glance) <= len(PAPER_CLAIMS) + 8
    rendered = [re.sub(r"\[([^]]*)\]\([^)]*\)", r"\1", row).replace("**", "") for row in rows]
    assert max(map(len, rendered)) <= 100
    for row, entry in zip(rows, registry["claims"], strict=True):
        shown = [cell.split("**")[1] for cell in row.strip("| ").split(" | ")[2:]]
        columns = entry["columns"]
        expected = [columns[law if law in columns else ANY_LAW]["status"] for law in JUDGED_LAWS]
        assert shown == expected
    gallery = registry["gallery"]
    assert [g["json"] for g in gallery] == [
        "../checks/a/region-1.json",
        "../checks/a/region-2.json",
    ]
    assert gallery[0]["picture"] == "../checks/a/region-1.png" and gallery[1]["picture"] is None
    assert "![region](../checks/a/region-1.png)" in text and "| no picture |" in text
    assert "| crossed | an accepted step lies past the bound | 0.04 |" in text


def _piece(status: str, iid: dict[str, Any] | None, check: str = "barrier") -> Evidence:
    return Evidence(check, "paper-static", "paper", PAPER_DESIGN, status, iid=iid)


def test_a_cells_figure_is_its_weakest_bound_or_its_largest_violated_share() -> None:
    def cell(status: str, *evidence: Evidence) -> claims.ClaimCell:
        return claims.ClaimCell(status, evidence)

    judged = {"n": 1120, "violations": 0, "upper_95": 2.67e-3, "inconclusive": 880}
    every = {"n": 2000, "violations": 0, "upper_95": 1.4967e-3}
    held = cell("holds", _piece("holds", every), _piece("holds", judged))
    assert held.figure == "p ≤ 2.7e-3, 56% judged"
    assert cell("holds", _piece("holds", every)).figure == "p ≤ 1.5e-3"
    assert cell("holds", _piece("holds", None)).figure == "no i.i.d."
    assert cell("holds", _piece("holds", None, "run:region")).figure == "paper's runs"
    few = {"n": 1982, "violations": 870, "upper_95": 0.46}
    many = {"n": 2000, "violations": 1990, "upper_95": 1.0}
    broken = cell("violated", _piece("violated", few), _piece("violated", many))
    assert broken.figure == "1,990 of 2,000"
    assert cell("violated", _piece("violated", None)).figure == "confirmed"
    assert cell("unresolved", _piece("unresolved", few)).figure == ""


def test_claims_refuses_a_json_out_and_a_malformed_feasible_set(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    _write_summary(tmp_path / "c" / "a", "paper-static", "paper", {"barrier": {"status": "holds"}})
    assert main(["claims", str(tmp_path / "c"), "--out", str(tmp_path / "claims.json")]) == 2
    assert "is markdown" in capsys.readouterr().err
    (tmp_path / "f.json").write_text("{")
    argv = ["claims", str(tmp_path / "c"), "--out", str(tmp_path / "c.md")]
    assert main([*argv, "--feasible-set", str(tmp_path / "f.json")]) == 2
    assert "is not JSON" in capsys.readouterr().err


def test_differences_name_the_claim_and_the_column(tmp_path: Path) -> None:
    _write_summary(tmp_path / "a", "paper-static", "paper", {"barrier": {"status": "violated"}})
    _write_summary(
        tmp_path / "b", "paper-static", "sign-corrected", {"barrier": {"status": "holds"}}
    )
    derived = build_registry(tmp_path, tmp_path, claims=(_BARRIER,))
    committed = derived.to_json()
    assert differences(committed, derived) == []
    edited = json.loads(json.dumps(committed))
    edited["claims"][0]["columns"]["sign-corrected"]["status"] = "violated"
    assert differences(edited, derived) == [
        "claim test-barrier, column sign-corrected: committed status 'violated', re-derived 'holds'"
    ]
    edited = json.loads(json.dumps(committed))
    edited["claims"][0]["columns"]["sign-corrected"]["confidence"] = "0 of 10,000; p ≤ 3.0e-4"
    assert differences(edited, derived) == [
        "claim test-barrier, column sign-corrected: committed confidence '0 of 10,000; p ≤ "
        "3.0e-4', re-derived 'no i.i.d. figure for barrier on paper-static'"
    ]
    assert differences({"claims": []}, derived) == [
        "claim test-barrier: not in the committed registry"
    ]


def test_every_holds_says_what_it_rests_on(tmp_path: Path) -> None:
    """A searched ``holds`` carries the weakest i.i.d. bound among its evidence, or says it has
    none; a claim about the base runs says it is deterministic; other statuses carry nothing."""
    from verification.iid import clopper_pearson_upper

    def figure(k: int, n: int) -> dict[str, Any]:
        return {"n": n, "violations": k, "upper_95": clopper_pearson_upper(k, n)}

    entry = {"status": "holds", "iid": figure(0, 1000)}
    _write_summary(tmp_path / "a", "paper-static", "sign-corrected", {"barrier": entry})
    _write_summary(tmp_path / "b", "paper-static", "paper", {"barrier": {"status": "holds"}})
    registry = build_registry(tmp_path, tmp_path, claims=(_BARRIER,))
    cells = registry.claims[0].cells
    assert cells["sign-corrected"].confidence == "0 of 1,000; p ≤ 3.0e-3 (barrier on paper-static)"
    assert cells["paper"].confidence == "no i.i.d. figure for barrier on paper-static"
    weaker = {"status": "holds", "iid": figure(0, 100)}
    _write_summary(tmp_path / "c", "paper-static", "sign-corrected", {"barrier": weaker})
    registry = build_registry(tmp_path, tmp_path, claims=(_BARRIER,))
    assert registry.claims[0].cells["sign-corrected"].confidence == (
        "0 of 100; p ≤ 3.0e-2 (barrier on paper-static, the weakest of 2)"
    )
    figure_2 = next(c for c in claims.PAPER_CLAIMS if c.id == "figure-2")
    ran = build_registry(tmp_path, tmp_path, claims=(figure_2,)).claims[0].cells["paper"]
    assert ran.status == "holds" and ran.confidence == (
        "deterministic: the base runs themselves (run:constraint; each agrees under the fast "
        "path and DOP853)"
    )
    _write_summary(tmp_path / "d", "paper-static", "paper", {"barrier": {"status": "violated"}})
    registry = build_registry(tmp_path, tmp_path, claims=(_BARRIER,))
    assert registry.claims[0].cells["paper"].confidence is None


def test_a_claim_about_one_step_of_the_proof_carries_that_steps_figure(tmp_path: Path) -> None:
    from verification.iid import clopper_pearson_upper

    steps = {
        "(19)": {"n": 500, "violations": 0, "upper_95": clopper_pearson_upper(0, 500)},
        "(32)": {"n": 500, "violations": 60, "upper_95": clopper_pearson_upper(60, 500)},
    }
    entry = {
        "status": "violated",
        "detail": "(32) at sample 0 (t = 1): excess 1, scale 1",
        "iid": {"n": 500, "violations": 60, "upper_95": steps["(32)"]["upper_95"], "steps": steps},
    }
    for scenario in ("paper-static", "paper-dynamic"):
        _write_summary(tmp_path / scenario, scenario, "paper", {"proof_steps": entry})
    eq_19 = next(c for c in claims.PAPER_CLAIMS if c.id == "eq-19")
    cell = build_registry(tmp_path, tmp_path, claims=(eq_19,)).claims[0].cells["paper"]
    # (19) is proved; the figure of the step's draws stands beside the proof.
    assert cell.status == "proved"
    assert cell.confidence == (
        "proved by proof:(19) on the region each states; sampled beside it: 0 of 500; "
        "p ≤ 6.0e-3 (proof_steps on paper-static, the weakest of 2)"
    )
    # Draws that broke (19) itself, though the shrunk counterexample is at (32): never holds.
    steps["(19)"] = {"n": 500, "violations": 2, "upper_95": clopper_pearson_upper(2, 500)}
    _write_summary(tmp_path / "paper-static", "paper-static", "paper", {"proof_steps": entry})
    cell = build_registry(tmp_path, tmp_path, claims=(eq_19,)).claims[0].cells["paper"]
    assert cell.status == "unresolved" and cell.confidence is None


def test_workspace_checks_add_iid_states_and_their_bound(monkeypatch: pytest.MonkeyPatch) -> None:
    result = claims.workspace_check("property-1", paper_static(), draws=500)
    assert result.status == "holds" and result.iid is not None
    assert result.iid["n"] == 500 and result.iid["violations"] == 0
    assert result.iid["upper_95"] == pytest.approx(1 - 0.05 ** (1 / 500))
    real = claims.random_workspace

    def negative_mass(*args: Any, **kwargs: Any) -> claims.Workspace:
        return dataclasses.replace(real(*args, **kwargs), robot=Robot(m1=-1.4))

    monkeypatch.setattr(claims_evidence, "random_workspace", negative_mass)  # the grid stays right
    broken = claims.workspace_check("property-1", paper_static(), draws=500)
    assert broken.status == "violated" and broken.iid is not None
    assert 0 < broken.iid["violations"] <= 500 and "i.i.d. states: " in broken.detail


# -- the CI check of the committed registry ------------------------------------------------


def _committed() -> dict[str, Any]:
    if not COMMITTED.is_file():
        pytest.skip(f"{COMMITTED} is not committed: regenerate it with nox -s reports")
    if EXAMPLE_PLUGIN not in designs():  # the committed registry proves its shape too
        pytest.skip(f"the example plug-in {EXAMPLE_PLUGIN} is not installed (nox installs it)")
    data: dict[str, Any] = json.loads(COMMITTED.read_text(encoding="utf-8"))
    return data


@pytest.fixture(scope="module")
def derived() -> claims.Registry:
    return build_registry(CHECKS, REPORTS, REPORTS / "feasible-set.json")


def _evidence(
    registry: dict[str, Any], status: str, cells: tuple[str, ...] = ()
) -> list[tuple[str, str, Evidence]]:
    """``(claim, column, evidence)`` of every counting evidence of ``status`` in cells of that
    status (or of one of ``cells``), from a ``claims.json`` document."""
    out = []
    for claim in registry["claims"]:
        for column, cell in claim["columns"].items():
            if cell["status"] not in (status, *cells):
                continue
            for entry in cell["evidence"]:
                if entry["counts"] and entry["status"] == status:
                    out.append((claim["id"], column, Evidence(**entry)))
    return out


def _document(derived: claims.Registry) -> dict[str, Any]:
    """The committed registry if there is one, else the one derived from the committed files."""
    return json.loads(COMMITTED.read_text()) if COMMITTED.is_file() else derived.to_json()


def test_every_committed_status_is_rederived(derived: claims.Registry) -> None:
    found = differences(_committed(), derived)
    assert not found, "re-derived statuses differ from reports/claims.json:\n" + "\n".join(found)


def test_every_violated_status_replays_from_its_committed_counterexample(
    derived: claims.Registry,
) -> None:
    replays: dict[Path, claims.Replay] = {}
    failures = []
    for claim, column, evidence in _evidence(_document(derived), "violated"):
        if evidence.counterexample is None:  # a numerical check: recomputed by the test above
            continue
        path = REPORTS / evidence.counterexample
        if path not in replays:
            replays[path] = claims.replay_evidence(path)
        if not replays[path].confirmed:
            failures.append(f"claim {claim}, column {column}: {path.name}: {replays[path].detail}")
    assert not failures, "\n".join(failures)


def test_every_holds_status_survives_a_small_search(
    derived: claims.Registry, tmp_path: Path
) -> None:
    from verification.search import run_check

    wanted: dict[tuple[str, str, Any], set[str]] = {}
    owners: dict[tuple[str, str, Any, str], list[str]] = {}
    # A proved cell's sampled evidence is searched as a holds cell's is; a column under a
    # torque limit is searched under that limit.
    for claim, column, evidence in _evidence(_document(derived), "holds", ("proved",)):
        if evidence.check in PROPERTIES and column != ANY_LAW:
            limit = tuple(evidence.torque_limit) if evidence.torque_limit else None
            key = (evidence.scenario, evidence.law, limit)
            wanted.setdefault(key, set()).add(evidence.check)
            owners.setdefault((*key, evidence.check), []).append(claim)
    failures = []
    for (scenario, law, limit), names in sorted(wanted.items(), key=str):
        base = SCENARIOS[scenario][0](law=law, horizon=SMALL_HORIZON, torque_limit=limit)
        out = tmp_path / f"{scenario}-{law}-{limit}"
        out.mkdir()
        summary = run_check(
            base,
            scenario_name=scenario,
            law=law,
            examples=SMALL_EXAMPLES,
            seed=0,
            out=out,
            names=tuple(n for n in PROPERTIES if n in names),
            shrink=False,
        )
        for name, result in summary.properties.items():
            if result.status in ("violated", "harness defect", "unresolved"):
                for claim in owners[(scenario, law, limit, name)]:
                    failures.append(
                        f"claim {claim}, law {law}, torque limit {limit}: {name} "
                        f"{result.status} on {scenario}"
                    )
    assert not failures, "\n".join(failures)


def test_the_ci_check_runs_on_a_copy_of_generated_reports(tmp_path: Path) -> None:
    """The registry of a copy of the committed summaries, written and read back, agrees with
    itself; edited, it names the claim and column."""
    copy = tmp_path / "reports"
    shutil.copytree(CHECKS, copy / "check", ignore=shutil.ignore_patterns("*.rrd", "*.png"))
    assert main(["claims", str(copy / "check"), "--out", str(copy / "claims.md")]) == 0
    document = json.loads((copy / "claims.json").read_text())
    rederived = build_registry(copy / "check", copy, copy / "feasible-set.json")
    assert differences(document, rederived) == []
    lemma = next(c for c in document["claims"] if c["id"] == "lemma-1")
    edited = "holds" if lemma["columns"]["paper"]["status"] != "holds" else "violated"
    lemma["columns"]["paper"]["status"] = edited
    (copy / "claims.json").write_text(json.dumps(document))
    found = differences(json.loads((copy / "claims.json").read_text()), rederived)
    assert found == [
        f"claim lemma-1, column paper: committed status {edited!r}, "
        f"re-derived {rederived.by_id()['lemma-1'].cells['paper'].status!r}"
    ]


def test_a_replay_that_no_longer_violates_is_not_confirmed(tmp_path: Path) -> None:
    from verification.rechecks import scenario_to_json

    scenario = paper_static(law="sign-corrected", horizon=4.0)
    path = tmp_path / "barrier-1.json"
    path.write_text(json.dumps({"property": "barrier", "scenario": scenario_to_json(scenario)}))
    again = claims.replay_evidence(path)
    assert not again.violated and not again.confirmed and again.name == "barrier"
    path.write_text(json.dumps({"property": "proof_steps", "scenario": scenario_to_json(scenario)}))
    with pytest.raises(ValueError, match="proof_steps needs 'states'"):
        claims.replay_evidence(path)


def test_search_columns_name_the_design_and_the_seed_when_they_differ(tmp_path: Path) -> None:
    checks = tmp_path / "checks"
    _write_summary(checks / "a", "paper-static", "paper", {"barrier": {"status": "holds"}})
    _write_summary(
        checks / "b",
        "paper-static",
        "paper",
        {"barrier": {"status": "not applicable"}},
        design="quadratic",
    )
    (checks / "b" / "summary.json").write_text(
        (checks / "b" / "summary.json").read_text().replace('"seed": 0', '"seed": 7')
    )
    out = tmp_path / "claims.md"
    assert main(["claims", str(checks), "--out", str(out)]) == 0
    lines = out.read_text().splitlines()
    searches = lines[lines.index("## Searches") :]
    header = next(line for line in searches if line.startswith("| property |"))
    assert "paper-static, law `paper`, seed 0" in header
    assert "paper-static, law `paper`, design `quadratic`, seed 7" in header
    registry = json.loads((tmp_path / "claims.json").read_text())
    theorem = next(c for c in registry["claims"] if c["id"] == "theorem-1-i")
    # The quadratic design's summary is shown, but does not bear on the paper's design.
    summaries = [e["summary"] for e in theorem["columns"]["paper"]["evidence"]]
    assert summaries == ["checks/a/summary.json", None]  # paper-dynamic: no summary


def test_a_run_check_the_two_integrators_disagree_on_is_unresolved(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """Figures' claims are judged on the base run under both integrators; planted here, a
    DOP853 run that leaves the region makes the check ``unresolved``, never ``holds``."""
    from verification.simulation import simulate

    real = claims.paper_run
    outside = simulate(paper_static(design="quadratic", law="sign-corrected", horizon=2.0))

    def planted(scenario: str, law: str, independent: bool, *where: Any) -> Any:
        return outside if independent else real(scenario, law, False, *where)

    monkeypatch.setattr(claims_evidence, "paper_run", planted)
    claims.numerical_check.cache_clear()
    try:
        result = claims.numerical_check("run:constraint", "paper-static", "sign-corrected")
    finally:
        claims.numerical_check.cache_clear()
    assert result.status == "unresolved" and "the integrators disagree" in result.detail


def test_the_torque_a_run_needs_is_its_peak_and_a_diverging_run_violates_it(
    tmp_path: Path,
) -> None:
    """run:torque on the paper's runs: the peak is the trace's own largest |tau_i|; a run whose
    torque diverges (the quadratic design under the printed law) is violated, and as another
    design than the paper's it is shown beside the claim's evidence without counting."""
    from verification.simulation import simulate

    found = claims.numerical_check("run:torque", "paper-static", "sign-corrected")
    peak = np.abs(np.asarray(simulate(paper_static(law="sign-corrected")).tau)).max(axis=0)
    assert found.status == "holds"
    assert found.detail.startswith(f"peak |tau| {[float(f'{v:.4g}') for v in peak]} N m")
    diverging = claims.numerical_check("run:torque", "paper-static", "paper", None, "quadratic")
    assert diverging.status == "violated" and "diverged" in diverging.detail
    (claim,) = [c for c in PAPER_CLAIMS if c.id == "torque-need"]
    _write_summary(tmp_path / "a", "paper-static", "paper", {"barrier": {"status": "holds"}})
    picked = dataclasses.replace(
        claim, space=dataclasses.replace(claim.space, scenarios=("paper-static",))
    )
    cell = build_registry(tmp_path, tmp_path, claims=(picked,)).claims[0].cells["paper"]
    by_design = {e.design: e for e in cell.evidence}
    assert by_design["quadratic"].status == "violated" and not by_design["quadratic"].counts
    assert cell.status == by_design[PAPER_DESIGN].status == "holds"


def test_a_proof_step_on_a_run_that_stops_at_the_barrier_judges_only_its_domain(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """The printed law under a 5 N m limit drives the paper's own static run into the barrier
    at 27.16 s: the sample there (|xi| = 1) is outside every step's domain and is not judged,
    and says so; a margin undefined inside the domain is inconclusive, never a silent NaN."""
    from verification import properties

    found = claims.numerical_check("run:(19)", "paper-static", "paper", (5.0, 5.0))
    assert found.status == "holds"
    assert "1 at the barrier, where the run stopped (|xi| = 1)" in found.detail
    real = properties.proof_margins

    def planted(*args: Any) -> Any:
        margins = real(*args)
        margins["(19)"][3] = np.nan
        return margins

    monkeypatch.setattr(properties, "proof_margins", planted)
    claims.numerical_check.cache_clear()
    try:
        undefined = claims.numerical_check("run:(19)", "paper-static", "sign-corrected")
    finally:
        claims.numerical_check.cache_clear()
    assert undefined.status == "inconclusive"
    assert "undefined at 1 of 120 states of the run inside the barrier's domain" in undefined.detail
