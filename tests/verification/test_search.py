"""The search end to end: find, shrink, confirm and record a violation; stay quiet otherwise."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from helpers import run_python
from rerun.chunk import RrdReader

import verification.fastpath
from controller import LAWS, AdaptationLaw, Scenario, paper_dynamic, paper_static
from verification import Trace, catalog, properties
from verification.fastpath import DEFECT_CODES, MUTANTS
from verification.properties import Verdict
from verification.rechecks import scenario_from_json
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
    record = json.loads((tmp_path / found.json).read_text())
    assert record["property"] == "barrier" and record["confirmed"] is True
    assert scenario_from_json(record["scenario"]) == scenario_from_json(found.scenario)
    # Shrinking goes to the paper's own scenario: the defect alone breaks the claim.
    assert scenario_from_json(record["scenario"]) == paper_static(law="mutant-coupling-sign")
    assert record["recording"] == found.recording  # beside the JSON, named relative to it
    reader = RrdReader(tmp_path / found.recording)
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
    assert all(r.status == "holds" and r.violations == 0 for r in summary.properties.values())
    # Trace properties count distinct scenarios, state properties distinct sampled states too.
    assert summary.properties["proof_steps"].examples == summary.examples >= 15
    assert 1 <= summary.properties["barrier"].examples <= summary.examples
    assert not list(tmp_path.iterdir())
    document = summary.to_json()
    assert set(document["properties"]) == set(summary.properties)


def test_a_violation_seen_by_another_search_is_never_holds(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """``barrier`` is violated on one example only, the first new one of ``constraint``'s search.

    Its own search ran first and never saw it; the property must still not hold.
    """
    real = properties.check_trace
    calls: list[Scenario] = []
    plant_at: list[int] = []

    def plant(
        trace: Trace, names: tuple[str, ...] = catalog.TRACE_PROPERTIES, requirements: Any = ()
    ) -> dict:
        found = real(trace, names, requirements)
        if trace.method != "fast" or "barrier" not in names:
            return found  # the re-check sees the real properties; a shrink prefix judges one
        calls.append(trace.scenario)
        estimate = abs(trace.scenario.theta_hat0[0])
        if "constraint" in names and estimate > 0:  # shrinking then has work to do
            # Late in the run, so that its shrinking runs whole examples, not prefixes.
            late = 0.9 * trace.scenario.horizon
            found["constraint"] = Verdict("constraint", "violated", -estimate, late, "planted")
        if plant_at and len(calls) == plant_at[0]:
            found["barrier"] = Verdict("barrier", "violated", -0.5, 0.0, "planted")
        return found

    monkeypatch.setattr(properties, "check_trace", plant)
    settings = dict(
        scenario_name="paper-static",
        law="sign-corrected",
        examples=5,
        seed=0,
        out=tmp_path,
        recheck_limit=1,
    )
    base = paper_static(law="sign-corrected", horizon=1.0)
    alone = run_check(base, names=("barrier",), **settings)  # type: ignore[arg-type]
    assert alone.properties["barrier"].status == "holds"
    plant_at.append(len(calls) + 1)  # the first example barrier's own search never drew
    calls.clear()
    summary = run_check(base, names=("barrier", "constraint"), **settings)  # type: ignore[arg-type]
    assert len(calls) >= plant_at[0], "the planted example was never drawn: the test proves nothing"
    barrier = summary.properties["barrier"]
    assert barrier.violations == 1 and barrier.status != "holds"
    # The re-check runs the real property, which holds: a planted artifact, checked once.
    assert barrier.status == "spurious-only" and len(barrier.checked) == 1
    assert not barrier.checked[0].confirmed and barrier.checked[0].outcome == "spurious"


def test_unchecked_violations_make_a_property_unresolved_not_spurious(tmp_path: Path) -> None:
    from verification.search import Tally, status_of

    tally = Tally(started=True, searched=True, examples=10, held=7)
    scenario = paper_static(horizon=1.0)
    verdict = Verdict("barrier", "violated", -1.0, 0.0, "")
    tally.seen = [(scenario, None, verdict)] * 3
    assert status_of(tally) == "unresolved"
    assert status_of(Tally(started=True, searched=True, examples=4, held=0)) == "inconclusive"
    assert status_of(Tally(started=True, examples=4, held=4)) == "interrupted"
    assert status_of(Tally(examples=4, held=4)) == "not searched"


def test_a_defect_of_the_fast_path_alone_is_a_harness_defect_never_spurious(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The kernel runs g with the wrong sign for a law the controller/ path runs correctly.

    The artifact re-check (same compiled equations) confirms the violation; the independent
    controller/ implementation does not: that is a defect of the harness.
    """
    law = "hidden-defect"
    monkeypatch.setitem(LAWS, law, AdaptationLaw(law, -1.0, "sign-corrected; kernel broken"))
    # A defect of the fast path alone, as a harness defect's law is: the kernel reads its code
    # by the law's name; controller/ runs the law as written.
    sign = next(m.code for m in MUTANTS if m.name == "coupling-sign")
    monkeypatch.setitem(DEFECT_CODES, law, sign)
    summary = run_check(
        paper_static(law=law, horizon=5.0),
        scenario_name="paper-static",
        law=law,
        examples=5,
        seed=0,
        out=tmp_path,
        names=("barrier",),
    )
    barrier = summary.properties["barrier"]
    assert barrier.status == "harness defect", barrier
    found = barrier.counterexample
    assert found is not None and found.outcome == "disagreement" and not found.confirmed
    assert found.faithfulness.startswith("disagrees")
    record = json.loads((tmp_path / found.json).read_text())
    assert record["outcome"] == "disagreement" and record["confirmed"] is False
    assert record["faithfulness"]["verdict"] == "disagrees"


def test_the_search_steers_toward_small_margins(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Hypothesis maximises what ``target`` observes, so the search observes ``-margin``.

    (It used to observe the margin itself, steering every search away from violations.)
    """
    import hypothesis

    seen: list[tuple[float, str]] = []
    margins: list[float] = []
    real = properties.check_trace

    def recorded(
        trace: Trace, names: tuple[str, ...] = catalog.TRACE_PROPERTIES, requirements: Any = ()
    ) -> dict:
        found = real(trace, names, requirements)
        margins.append(found["barrier"].margin)
        return found

    monkeypatch.setattr(properties, "check_trace", recorded)
    monkeypatch.setattr(hypothesis, "target", lambda value, label: seen.append((value, label)))
    run_check(
        paper_static(law="sign-corrected", horizon=1.0),
        scenario_name="paper-static",
        law="sign-corrected",
        examples=3,
        seed=0,
        out=tmp_path,
        names=("barrier",),
    )
    assert seen and all(label == "barrier" for _, label in seen)
    assert {value for value, _ in seen} <= {-m for m in margins}


def test_a_recording_holds_at_most_a_few_thousand_steps() -> None:
    """A crawl toward the barrier takes ~1e5 steps; a recording keeps its ends and the violation."""
    from verification.recordings import MAX_STEPS, thinned

    trace = simulate_long()
    verdict = properties.check_trace(trace, ("barrier",))["barrier"]
    short, kept = thinned(trace, verdict, limit=500)
    assert len(short.t) <= 500 and short.t[0] == trace.t[0] and short.t[-1] == trace.t[-1]
    assert kept.series is not None and len(kept.series) == len(short.t)
    assert verdict.time in short.t
    assert MAX_STEPS <= 5000


def simulate_long() -> Trace:
    from verification import simulate

    return simulate(paper_static(law="sign-corrected", horizon=10.0))


_SEARCH_IN_A_PROCESS = """
import json, sys
from pathlib import Path
sys.path.insert(0, sys.argv[1])
if sys.argv[2] == "import more":
    import matplotlib.pyplot
    import many_numbers
from controller import paper_static
from verification.search import run_check
summary = run_check(
    paper_static(law="sign-corrected", horizon=3.0),
    scenario_name="paper-static",
    law="sign-corrected",
    examples=60,
    seed=3,
    out=Path(sys.argv[3]),
    names=("bounded",),
    shrink=False,
)
bounded = summary.properties["bounded"]
print(json.dumps([summary.examples, bounded.violations, bounded.min_margin]))
"""


def test_a_seed_gives_the_same_examples_whatever_the_process_imported(tmp_path: Path) -> None:
    """Hypothesis draws numbers from the source of every local module imported so far; the
    searches run without them, so one seed gives one search in any process.

    Without that guard the second process, which imported a module of numbers inside the
    strategies' ranges (and matplotlib.pyplot), draws other examples.
    """

    numbers = np.linspace(-1.0, 5.0, 400)
    (tmp_path / "many_numbers.py").write_text(
        "".join(f"N{i} = {value!r}\n" for i, value in enumerate(numbers.tolist()))
    )
    found = []
    for imports in ("import nothing", "import more"):
        out = tmp_path / imports.replace(" ", "-")
        out.mkdir()
        done = run_python(_SEARCH_IN_A_PROCESS, str(tmp_path), imports, str(out), timeout=300)
        found.append(json.loads(done.stdout.strip().splitlines()[-1]))
    assert found[0][0] >= 30, found
    assert found[0] == found[1]


def test_a_counterexample_shrunk_on_prefixes_is_judged_over_the_whole_horizon(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """While region's exit is shrunk, candidates run only a prefix of the horizon; the minimal
    example is re-run, confirmed and recorded over all of it."""
    import verification.rechecks._audit as audit
    import verification.search._persist as persist

    horizons: list[float] = []
    real = persist.simulate

    def recorded(scenario: Scenario, **kwargs: object) -> Trace:
        until = kwargs.get("until")
        horizons.append(scenario.horizon if until is None else until)  # type: ignore[arg-type]
        return real(scenario, **kwargs)  # type: ignore[arg-type]

    monkeypatch.setattr(persist, "simulate", recorded)  # the recording's run (Shown.run)
    monkeypatch.setattr(audit, "simulate", recorded)  # the search's runs (judged_run)
    base = paper_dynamic(law="sign-corrected", horizon=10.0)
    summary = run_check(
        base,
        scenario_name="paper-dynamic",
        law="sign-corrected",
        examples=200,
        seed=0,
        out=tmp_path,
        names=("region",),
    )
    region = summary.properties["region"]
    assert region.status == "violated", region
    found = region.counterexample
    assert found is not None and found.shrunk and found.kind == "crossed"
    assert any(h < base.horizon for h in horizons), "no candidate ran on a prefix"
    assert horizons[-1] == base.horizon, "the minimal example was not replayed whole"
    record = json.loads((tmp_path / found.json).read_text())
    assert record["scenario"]["horizon"] == base.horizon
    # Re-checked on the prefix first, which a violation at t < T / 2 confirms.
    assert f"over [0, {2 * found.time + 0.1:.4g}] s" in record["confirmation"]["method"]
    assert record["outcome"] == "confirmed"


@pytest.mark.parametrize("defect", verification.fastpath.HARNESS_DEFECTS, ids=lambda d: d.name)
def test_every_defect_of_the_fast_path_alone_is_a_harness_defect(
    defect: verification.fastpath.HarnessDefect, tmp_path: Path
) -> None:
    """Planted in the kernel only, under a law controller/ runs as written: never violated (a
    finding about the paper for a bug of the harness), never holds (a verdict resting on a
    wrong fast path). The audit of the fields at the examples' states is what catches the
    defects that move the loop without breaking a claim (a mirrored reference phase); the
    audit of the runs, those of the integrators (a run that stops short of what it reports,
    or raises). Each is planted under the law whose check exercises it."""
    summary = run_check(
        paper_static(law=defect.planted_law, horizon=5.0),
        scenario_name="paper-static",
        law=defect.planted_law,
        examples=3,
        seed=0,
        out=tmp_path,
        names=("barrier", "constraint", "bounded", "lyapunov", "alpha_c1", "proof_steps"),
        shrink=False,
        stop_at_first=True,
    )
    statuses = {name: result.status for name, result in summary.properties.items()}
    assert set(statuses.values()) == {"harness defect"}, statuses
    audit = summary.extra["audit"]
    assert audit["verdict"] == "disagrees", audit
    assert audit["worst_example"] is not None or audit["defects"], audit


def test_the_audit_compares_every_example_and_agrees_on_the_kernel_as_written(
    tmp_path: Path,
) -> None:
    summary = run_check(
        paper_dynamic(law="sign-corrected", horizon=5.0),
        scenario_name="paper-dynamic",
        law="sign-corrected",
        examples=6,
        seed=2,
        out=tmp_path,
        names=("barrier", "proof_steps"),
        iid=5,
    )
    audit = summary.extra["audit"]
    assert audit["verdict"] == "agrees" and 0 <= float(audit["worst"]) <= 1.0, audit
    # Every simulated example (search and i.i.d.) at up to four states, and each judged state.
    assert audit["examples"] >= summary.examples and audit["states"] >= 2 * audit["examples"]
    assert {r.status for r in summary.properties.values()} == {"holds"}


def test_a_holds_that_most_examples_could_not_judge_is_inconclusive() -> None:
    from verification.search import Tally, judged_enough

    tally = Tally(examples=10, held=4)
    assert judged_enough("holds", tally, None) == "inconclusive"
    tally = Tally(examples=10, held=5)
    assert judged_enough("holds", tally, None) == "holds"
    draws = {"n": 900, "inconclusive": 1100, "violations": 0}
    assert judged_enough("holds", tally, draws) == "inconclusive"
    assert judged_enough("violated", Tally(examples=10, held=1), None) == "violated"
