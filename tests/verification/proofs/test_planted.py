"""The planted false claims: each refuted at a certified point, and listed in the kill table."""

from __future__ import annotations

from pathlib import Path

import pytest

from controller import Robot
from verification import fastpath
from verification.proofs import PLANTED_CLAIMS, PlantedClaim, prove_property_3, refute_planted
from verification.search import _kill, kill_mutants


@pytest.mark.parametrize("claim", PLANTED_CLAIMS, ids=[c.name for c in PLANTED_CLAIMS])
def test_each_planted_claim_is_refuted_at_a_certified_point(claim: PlantedClaim) -> None:
    refutation = refute_planted(claim)
    assert refutation.refuted, refutation.proofs
    assert all(p.counterpoint is not None for p in refutation.refuted)
    assert str(refutation.refuted[0].counterpoint) in refutation.found


def test_a_true_claim_planted_as_false_is_not_refuted() -> None:
    true = PlantedClaim("true", "nothing", lambda: (prove_property_3(Robot()),))
    refutation = refute_planted(true)
    assert not refutation.refuted and refutation.found == "NOT REFUTED: proved"


def test_the_kill_table_has_a_row_per_planted_claim(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    """With the searches' defects taken out, the table is the proofs' rows and the interrupts'."""
    for name in ("MUTANTS", "CROSSABLE_DESIGNS", "HARNESS_DEFECTS"):
        monkeypatch.setattr(fastpath, name, ())
    monkeypatch.setattr(_kill, "_interrupts", lambda out: "exit 130 (not run here)")
    true = PlantedClaim("true", "nothing", lambda: (prove_property_3(Robot()),))
    monkeypatch.setattr("verification.proofs.PLANTED_CLAIMS", (*PLANTED_CLAIMS, true))
    table = kill_mutants(tmp_path, examples=1, seed=0)
    rows = {row.name: row for row in table.rows}
    assert [r.killed for n, r in rows.items() if n.startswith("proof: ")] == [True] * 3 + [False]
    assert rows["proof: true"].found.startswith("NOT REFUTED")
    assert table.total == 5 and table.killed == 4
