"""summary.json's typed schema: what the search writes reads back; what is wrong is named."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import pytest
from helpers import CELLS

from verification.search import (
    CheckSummary,
    Counterexample,
    PropertyEntry,
    PropertyResult,
    Summary,
    SummaryError,
)


def _written() -> dict[str, object]:
    result = PropertyResult(
        "barrier", "Theorem 1 (i)", "holds", 12, 0.25, None, iid={"n": 5, "violations": 0}
    )
    infinite = PropertyResult("lyapunov", "(32)", "inconclusive", 0, float("inf"), None)
    summary = CheckSummary(
        "paper-static", "paper", 3, 12, 20, 1.5, {"barrier": result, "lyapunov": infinite}
    )
    return summary.to_json()


def test_what_the_search_writes_reads_back() -> None:
    written = _written()
    read = Summary.from_json(json.loads(json.dumps(written)), "summary.json")
    assert (read.scenario, read.law, read.seed, read.examples) == ("paper-static", "paper", 3, 12)
    assert read.finished and read.design == "tv-asymmetric-blf"
    assert read.statuses() == {"barrier": "holds", "lyapunov": "inconclusive"}
    barrier = read.properties["barrier"]
    assert barrier.min_margin == 0.25 and barrier.iid == {"n": 5, "violations": 0}
    assert barrier.counterexample is None and barrier.files == ()
    assert read.properties["lyapunov"].min_margin is None  # written as null: not finite
    assert read.to_json() == json.loads(json.dumps(written))


def test_a_counterexample_the_search_writes_reads_back_with_its_figures() -> None:
    """The writer (``CheckSummary.to_json``) and the reader (``Summary``) agree on the fields
    of a violated property: its file, its re-checks, its time and its detail."""
    found = Counterexample(
        "barrier", {}, -0.5, 1.25, "left the box", "confirmed", "DOP853", "agrees", "b.rrd",
        "b.json", shrunk=True,
    )  # fmt: skip
    other = replace(found, json="c.json", outcome="spurious")
    result = PropertyResult(
        "barrier", "Theorem 1 (i)", "violated", 7, -0.5, found, violations=2,
        checked=(found, other),
    )  # fmt: skip
    written = CheckSummary("paper-static", "paper", 1, 7, 20, 2.0, {"barrier": result}).to_json()
    entry = Summary.from_json(json.loads(json.dumps(written)), "summary.json").properties["barrier"]
    assert (entry.status, entry.examples, entry.min_margin) == ("violated", 7, -0.5)
    assert (entry.counterexample, entry.time, entry.detail) == ("b.json", 1.25, "left the box")
    assert entry.checked == ("b.json", "c.json") and entry.files == ("b.json", "c.json")


COMMITTED = sorted(CELLS.glob("*/summary.json"))


@pytest.mark.parametrize("path", COMMITTED, ids=[p.parent.name for p in COMMITTED])
def test_every_committed_summary_reads(path: Path) -> None:
    read = Summary.read(path)
    assert read.cell is not None and read.cell["id"] == path.parent.name
    for entry in read.properties.values():
        assert all((path.parent / f).is_file() for f in entry.files)


@pytest.mark.parametrize(
    ("change", "named"),
    [
        ({"seed": None}, "'examples', 'seconds' and 'seed' must be numbers"),
        ({"properties": []}, "'properties' must map names to entries"),
        ({"properties": {"barrier": {"status": 1}}}, "property 'barrier': 'status' must be"),
        ({"properties": {"barrier": {"status": "holds", "min_margin": "x"}}}, "'min_margin'"),
        ({"properties": {"barrier": {"status": "holds", "checked": [1]}}}, "'checked'"),
    ],
)
def test_a_malformed_summary_is_refused_naming_the_field(
    change: dict[str, object], named: str
) -> None:
    with pytest.raises(SummaryError, match=named.replace("(", r"\(")):
        Summary.from_json({**_written(), **change}, "cell/summary.json")
    with pytest.raises(SummaryError, match="no 'law'"):
        Summary.from_json({k: v for k, v in _written().items() if k != "law"}, "s.json")


def test_an_entry_lists_its_counterexample_first_and_each_recheck_once() -> None:
    entry = PropertyEntry.from_json(
        {"status": "violated", "json": "a.json", "checked": [{"json": "a.json"}, {"json": "b"}]},
        "e",
    )
    assert entry.files == ("a.json", "b")
