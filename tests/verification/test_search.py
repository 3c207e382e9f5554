"""The search end to end: find, shrink, confirm and record a violation; stay quiet otherwise."""

from __future__ import annotations

import json
from pathlib import Path

from rerun.chunk import RrdReader

import verification.mutants  # noqa: F401  (registers the mutant laws)
from controller import paper_static
from verification.counterexample import scenario_from_json
from verification.search import run_check


def test_a_mutant_is_caught_shrunk_confirmed_and_recorded(tmp_path: Path) -> None:
    summary = run_check(
        paper_static(),
        scenario_name="paper-static",
        law="mutant-coupling-sign",
        examples=10,
        seed=0,
        out=tmp_path,
        names=("barrier",),
    )
    result = summary.properties["barrier"]
    assert result.status == "violated" and summary.violated
    found = result.counterexample
    assert found is not None and found.confirmed and found.margin < 0
    record = json.loads(Path(found.json).read_text())
    assert record["property"] == "barrier" and record["confirmed"] is True
    assert scenario_from_json(record["scenario"]) == scenario_from_json(found.scenario)
    # Shrinking goes to the paper's own scenario: the defect alone breaks the claim.
    assert scenario_from_json(record["scenario"]) == paper_static(law="mutant-coupling-sign")
    reader = RrdReader(Path(found.recording))
    paths = reader.store().schema().entity_paths()
    for path in ("/world/arm", "/signals/xi/1", "/signals/V/V2", "/margin/barrier", "/events"):
        assert path in paths, path
    assert not list(tmp_path.glob(".*")), "temporary files left behind"


def test_the_corrected_law_passes_a_short_search(tmp_path: Path) -> None:
    summary = run_check(
        paper_static(law="sign-corrected"),
        scenario_name="paper-static",
        law="sign-corrected",
        examples=15,
        seed=1,
        out=tmp_path,
        names=("barrier", "constraint", "bounded", "lyapunov", "proof_steps"),
    )
    assert not summary.violated
    assert all(r.status == "holds" and r.examples >= 15 for r in summary.properties.values())
    assert not list(tmp_path.iterdir())
    document = summary.to_json()
    assert set(document["properties"]) == set(summary.properties)
