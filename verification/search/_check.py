"""Search: Hypothesis looks for scenarios that break the claims, shrinks them, and we record them.

Each example draws a valid scenario around a base, simulates it on the fast path and checks
every selected property. Each property has a search of its own, steered by
``hypothesis.target`` on its margin, which stops at its first failure and shrinks it to a
minimal example; all searches share one seed and a cache of verdicts, so the examples they have
in common are computed once. On the final replay of a minimal example, and only then, the
violation is confirmed with an independent integrator and written as ``<property>-<hash>.rrd``
and ``.json`` in the output folder.
"""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import hashlib
import json
import math
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import hypothesis
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import strategies as st
from hypothesis.control import current_build_context

from controller import Scenario, ScenarioError
from verification import catalog, properties, rechecks, recordings
from verification.files import write_atomic
from verification.panel import Panel, scenario_changes
from verification.properties import Verdict
from verification.rechecks import (
    PREFIX_SLACK,
    Audit,
    harness_failure,
    interrupted_by,
    judged_run,
    judged_states,
)
from verification.scenarios import SampledStates, sampled_states, scenarios
from verification.search._coverage import coverage, state_coverage
from verification.search._results import CheckSummary, Counterexample, PropertyResult, versions
from verification.search._status import Tally, property_status
from verification.simulation import Trace, simulate

if TYPE_CHECKING:
    from verification.iid import IidResult


class Violation(AssertionError):
    """An example broke one or more properties; the message names them and their files."""


def _stem(name: str, scenario: Scenario, states: SampledStates | None) -> str:
    """``<property>-<hash>``, the hash over the scenario and the sampled states, if any."""
    text = json.dumps(rechecks.scenario_to_json(scenario), sort_keys=True).encode()
    if states is not None:
        text += states.t.tobytes() + states.y.tobytes()
    return f"{name}-{hashlib.sha256(text).hexdigest()[:10]}"


def _record(
    name: str,
    base: Scenario,
    scenario: Scenario,
    verdict: Verdict,
    trace: Trace | None,
    states: SampledStates | None,
    out: Path,
    shrunk: bool,
    on_step: Callable[[str, float], None] | None = None,
    audit: Audit | None = None,
) -> Counterexample:
    """Re-check one violation and write its recording and JSON; return where they went.

    ``on_step`` is told which re-check runs and how far it got in simulated time. Where the
    ``audit`` already found the fast path unfaithful, that answers the faithfulness question
    and ``controller/`` is not run again.
    """

    def stepping(label: str) -> Callable[[float], None] | None:
        if on_step is None:
            return None
        return lambda t: on_step(label, t)

    try:
        confirmation, confirming = rechecks.confirm(
            scenario,
            name,
            states,
            stepping(f"is {name}'s violation an artifact? DOP853"),
            until=2.0 * verdict.time + PREFIX_SLACK,
            at=verdict.time,
        )
        if audit is not None and audit.disagrees:
            faithful = rechecks.Faithfulness("disagrees", "the search's audit", audit.describe())
        else:
            faithful = rechecks.check_faithful(
                scenario,
                name,
                confirmation,
                confirming,
                on_step=stepping(f"is the fast path faithful? controller/ on {name}"),
                states=states,
            )
    except Exception as error:
        # A re-check that says it covered what it did not, or that raised, decides nothing
        # about the claim: a defect of the harness, on this scenario.
        if interrupted_by(error):
            raise KeyboardInterrupt from error
        reason = harness_failure(error)
        if audit is not None:
            audit.flag(scenario, reason)
        confirmation = rechecks.Confirmation(
            "inconclusive", verdict.margin, verdict.time, "re-check", reason
        )
        confirming = None
        faithful = rechecks.Faithfulness("disagrees", "the harness's own run", reason)
    outcome = rechecks.outcome_of(confirmation, faithful)
    described = rechecks.scenario_to_json(scenario)
    stem = _stem(name, scenario, states)
    shown = Shown(name, scenario, verdict, trace, states, confirmation, confirming, faithful)
    recording = write_shown(out / f"{stem}.rrd", shown, base)
    json_path = out / f"{stem}.json"
    write_atomic(
        json_path,
        rechecks.counterexample_json(
            name,
            scenario,
            verdict,
            confirmation,
            faithful,
            states,
            recording.name,
            shown.kind,
            shown.happened,
        ),
    )
    return Counterexample(
        property=name,
        scenario=described,
        margin=verdict.margin,
        time=verdict.time,
        detail=verdict.detail,
        outcome=outcome,
        confirmation=shown.confirmation_text,
        faithfulness=shown.faithfulness_text,
        recording=recording.name,
        json=json_path.name,
        shrunk=shrunk,
        kind=shown.kind,
        what_happened=shown.happened,
    )


@dataclass(frozen=True)
class Shown:
    """A re-checked violation, as its recording shows it: the run (the re-check's, when there is
    one), what happened, and both re-checks in words."""

    name: str
    scenario: Scenario
    verdict: Verdict
    trace: Trace | None
    states: SampledStates | None
    confirmation: rechecks.Confirmation
    confirming: Trace | None
    faithful: rechecks.Faithfulness

    @functools.cached_property
    def run(self) -> tuple[Trace, Verdict]:
        """The run the recording shows and the verdict on it (every sampled state's margin for
        a state property)."""
        if self.confirming is not None:
            verdict = properties.check_trace(self.confirming, (self.name,))[self.name]
            return self.confirming, verdict
        trace = self.trace if self.trace is not None else simulate(self.scenario)
        if self.states is not None:
            return trace, properties.check_states(self.scenario, self.states, (self.name,))[
                self.name
            ]
        return trace, self.verdict

    @functools.cached_property
    def _what(self) -> tuple[str, str]:
        shown = self.run[1] if self.confirming is not None else self.verdict
        return rechecks.violation_kind(self.confirming, shown, self.confirmation.outcome)

    @property
    def kind(self) -> str:
        """What the run did (:data:`verification.rechecks._counterexample.KINDS`)."""
        return self._what[0]

    @property
    def happened(self) -> str:
        """What the run did, in a sentence."""
        return self._what[1]

    @property
    def confirmation_text(self) -> str:
        """The artifact re-check in words."""
        c = self.confirmation
        return f"{c.method}: margin {c.margin:.4g}; {c.outcome}: {c.detail}"

    @property
    def faithfulness_text(self) -> str:
        """The faithfulness re-check in words."""
        f = self.faithful
        return f"{f.verdict}" + (f" ({f.method}): {f.detail}" if f.method else f": {f.detail}")


def write_shown(path: Path, shown: Shown, base: Scenario) -> Path:
    """Write the recording of a re-checked violation to ``path`` (atomically); ``base`` is the
    scenario the search varied, whose changes the verdict panel lists."""
    described = rechecks.scenario_to_json(shown.scenario)
    panel = Panel(
        claim=catalog.CLAIMS[shown.name],
        design=shown.scenario.design,
        law=shown.scenario.law,
        outcome=rechecks.outcome_of(shown.confirmation, shown.faithful),
        kind=shown.kind,
        what_happened=shown.happened,
        confirmation=shown.confirmation_text,
        faithfulness=shown.faithfulness_text,
        changes=scenario_changes(rechecks.scenario_to_json(base), described),
    )
    trace, verdict = shown.run
    return recordings.write_aside(path, trace, verdict, described, panel)


def amend(record_path: Path, faithful: rechecks.Faithfulness) -> None:
    """Write a later answer to 'is the fast path faithful?' into a counterexample's JSON and
    into the ``summary.json`` beside it, if that summary lists it.

    A disagreement turns the violation's outcome into ``disagreement`` and its property's status
    into ``harness defect``, whatever the search concluded before.
    """
    record = json.loads(record_path.read_text())
    record["faithfulness"] = dataclasses.asdict(faithful)
    if faithful.verdict == "disagrees":
        record["outcome"], record["confirmed"] = "disagreement", False
    write_atomic(record_path, (json.dumps(record, indent=2, allow_nan=True) + "\n").encode())
    summary_path = record_path.parent / "summary.json"
    if not summary_path.is_file():
        return
    summary = json.loads(summary_path.read_text())
    entry = summary.get("properties", {}).get(record.get("property"))
    if not isinstance(entry, dict):
        return
    text = f"{faithful.verdict} ({faithful.method}): {faithful.detail}"
    for checked in entry.get("checked", []):
        if checked.get("json") == record_path.name:
            checked["outcome"] = record["outcome"]
            if entry.get("json") == record_path.name:
                entry.update(
                    faithfulness=text, outcome=record["outcome"], confirmed=record["confirmed"]
                )
            if record["outcome"] == "disagreement":
                entry["status"] = "harness defect"
            write_atomic(summary_path, (json.dumps(summary, indent=2) + "\n").encode())
            return


def _guarded(describe: Callable[[], dict[str, Any]]) -> dict[str, Any]:
    """A part of the summary that must not take the summary down with it: what ``describe``
    returns, or the error it raised (a summary is written whatever failed after a finding)."""
    try:
        return describe()
    except Exception as error:  # any failure is reported in its place
        return {"error": f"{type(error).__name__}: {error}"}


def _since(start: float, moment: float | None) -> float | None:
    return None if moment is None else moment - start


def _clip(margin: float) -> float:
    return float(min(max(margin, -1e6), 1e6))


def _recheck(
    tally: Tally,
    name: str,
    base: Scenario,
    out: Path,
    limit: int,
    on_step: Callable[[str, float], None] | None = None,
    audit: Audit | None = None,
) -> None:
    """Re-check the worst violations a search saw but did not shrink, up to ``limit`` of them.

    Stops at the first confirmed one: one confirmed violation settles the status.
    """
    done = {c.json for c in tally.checked}
    for scenario, states, verdict in sorted(tally.seen, key=lambda item: item[2].margin):
        if len(tally.checked) >= limit or any(c.confirmed for c in tally.checked):
            return
        if f"{_stem(name, scenario, states)}.json" in done:
            continue
        found = _record(name, base, scenario, verdict, None, states, out, False, on_step, audit)
        done.add(found.json)
        tally.checked.append(found)
        if tally.counterexample is None or (found.confirmed and not tally.counterexample.confirmed):
            tally.counterexample = found


@contextlib.contextmanager
def _without_local_constants() -> Iterator[None]:
    """Run searches that draw the same examples for a seed whatever the process imported.

    Hypothesis also draws, now and then, numbers it finds in the source of every local module
    imported so far (``hypothesis.internal.conjecture.providers``): which those are depends on
    what the process happened to import (the Python API and the command line differ, and so
    does a session that imported ``matplotlib.pyplot``), and so, for one seed, would the
    examples. The searches run with that set empty; Hypothesis's own constants stay.

    Hypothesis offers no public setting for this (the hook belongs to its own provider), so
    its private ``_get_local_constants`` is swapped; ``tests/verification/test_hypothesis_hook.py``
    fails, naming the hook, when a release moves it.
    """
    from hypothesis.internal.conjecture import providers
    from hypothesis.internal.constants_ast import Constants

    real = providers._get_local_constants
    empty = Constants()
    providers._get_local_constants = lambda: empty
    providers.CONSTANTS_CACHE.cache.clear()
    try:
        yield
    finally:
        providers._get_local_constants = real
        providers.CONSTANTS_CACHE.cache.clear()


def _iid_phase(
    base: Scenario,
    law: str,
    n: int,
    seed: int,
    tallies: dict[str, Tally],
    progress: Callable[[int, int], None] | None,
    audit: Audit,
) -> IidResult:
    """The i.i.d. phase (:mod:`verification.iid`), its violations fed into the tallies.

    A violation only this phase saw counts for its property like every other one: the
    property cannot be ``holds``, and the violation is re-checked with the searches' others.
    """
    from verification.iid import run_iid

    result = run_iid(base, law, n, seed, tuple(tallies), progress, audit)
    for name, found in result.violating.items():
        tally = tallies[name]
        for scenario, states, verdict in found:
            tally.witness(scenario, verdict, states)
    return result


def run_check(
    base: Scenario,
    *,
    scenario_name: str,
    law: str,
    examples: int,
    seed: int,
    out: Path,
    names: tuple[str, ...] = catalog.PROPERTIES,
    progress: Callable[[str, int, dict[str, float]], None] | None = None,
    shrink: bool = True,
    stop_at_first: bool = False,
    recheck_limit: int = 5,
    on_update: Callable[[CheckSummary], None] | None = None,
    iid: int = 0,
) -> CheckSummary:
    """Search ``examples`` scenarios per property around ``base`` for violations of ``names``.

    One Hypothesis search per property, each shrinking its own first failure to a minimal
    example. All searches use the same seed, so they draw the same examples first; every
    example's verdicts on all properties are computed once and cached, and every verdict counts
    for its property, whichever search drew the example.

    Parameters
    ----------
    base
        The scenario the strategies vary and shrink toward.
    scenario_name, law
        Names for the summary; ``law`` is the adaptation law every example runs.
    examples
        Hypothesis's ``max_examples`` for each property's search; the searches together
        simulate more distinct examples than this (shrinking, and one search per property).
    seed
        Seed of the search; the same seed gives the same examples.
    out
        Folder for the counterexample files.
    names
        The properties to check.
    progress
        Called with the phase (``searching <property>``, ``shrinking <property>``,
        ``re-checking <property>``), the distinct examples run so far and the smallest margins.
    shrink
        Whether to shrink failing examples before recording them.
    stop_at_first
        Skip the remaining properties' searches once one has a confirmed counterexample, or
        once the audit (:mod:`verification.rechecks._audit`) found the fast path unfaithful;
        the skipped ones are ``not searched`` unless an example of another search violated them.
    recheck_limit
        Most re-checks per property. A property whose violations were not all re-checked, none
        confirmed, is ``unresolved``, not ``spurious-only``.
    on_update
        Called with the summary so far after each property's search, so that a check stopped
        at any moment leaves a summary of what it did.
    iid
        Scenarios of the i.i.d. phase (:mod:`verification.iid`), run after the searches with
        the same seed; 0 skips it. Its figures go into each property's ``iid`` entry, its
        distributions and the coverage of both phases into the summary.

    Notes
    -----
    A ``KeyboardInterrupt`` during the searches ends them: the summary returned then has
    ``state = "interrupted"`` and holds what was found until then.
    """
    return Check(
        base,
        scenario_name=scenario_name,
        law=law,
        examples=examples,
        seed=seed,
        out=out,
        names=names,
        progress=progress,
        shrink=shrink,
        stop_at_first=stop_at_first,
        recheck_limit=recheck_limit,
        on_update=on_update,
        iid=iid,
    ).run()


class Check:
    """One check in progress (:func:`run_check`): a Hypothesis search per property around one
    base, the verdicts they share (every example judged once, on every property), the tallies
    and the audit, then the i.i.d. phase and the re-checks of what was left unconfirmed."""

    def __init__(
        self,
        base: Scenario,
        *,
        scenario_name: str,
        law: str,
        examples: int,
        seed: int,
        out: Path,
        names: tuple[str, ...],
        progress: Callable[[str, int, dict[str, float]], None] | None,
        shrink: bool,
        stop_at_first: bool,
        recheck_limit: int,
        on_update: Callable[[CheckSummary], None] | None,
        iid: int,
    ) -> None:
        from verification.fastpath import fast_path

        # Refuses, before any search, a scenario the fast path cannot run, and writes a
        # plug-in design's fast path.
        fast_path(base)
        self.base, self.scenario_name, self.law = base, scenario_name, law
        self.examples, self.seed, self.out, self.names = examples, seed, out, names
        self.progress, self.shrink, self.stop_at_first = progress, shrink, stop_at_first
        self.recheck_limit, self.on_update, self.iid = recheck_limit, on_update, iid
        self.tallies = {name: Tally() for name in names}
        self.audit = Audit()
        self.trace_names = tuple(n for n in names if n not in catalog.STATE_PROPERTIES)
        self.state_names = tuple(n for n in names if n in catalog.STATE_PROPERTIES)
        # Trace verdicts depend on the scenario alone, state verdicts on the sampled states too.
        self.traced: dict[Scenario, dict[str, Verdict]] = {}
        self.prefixed: dict[tuple[Scenario, str], tuple[float, Verdict]] = {}
        self.simulated: set[Scenario] = set()  # on the whole horizon or on a prefix
        # The latest violation time of each instant-wise property's search: its shrink target.
        self.latest: dict[str, float] = {}
        self.sampled: dict[tuple[Scenario, bytes], dict[str, Verdict]] = {}
        self.visited: list[tuple[Scenario, SampledStates]] = []  # the states judged, for coverage
        self.phases = [Phase.explicit, Phase.reuse, Phase.generate, Phase.target]
        self.phases += [Phase.shrink] if shrink else []
        self.phase = "searching"
        self.shown = 0.0  # when a re-check's progress was last shown
        # The region search starts inside the region as stated: (33) also admits starts
        # outside it, where region is not judged, and what it asks is whether the dynamics
        # leave it.
        self.strategy = {
            name: scenarios(base, law, inside_region=name == "region") for name in names
        }
        self.start = time.perf_counter()
        self.state = "finished"
        self.drawn: IidResult | None = None

    def distinct(self) -> int:
        """Distinct examples judged so far: simulated scenarios, or sampled (scenario, states)."""
        return max(len(self.simulated), len(self.sampled))

    def _margins(self) -> dict[str, float]:
        return {n: t.min_margin for n, t in self.tallies.items()}

    def count(
        self, verdicts: dict[str, Verdict], scenario: Scenario, states: SampledStates | None
    ) -> dict[str, Verdict]:
        """Tally one example's verdicts; what is kept of them (without their series)."""
        for name, verdict in verdicts.items():
            self.tallies[name].judge(scenario, states, verdict)
        return {n: replace(v, series=None) for n, v in verdicts.items()}

    def on_prefix(self, scenario: Scenario, name: str, until: float) -> Verdict:
        """``name``'s verdict on the run's first steps, up to ``until``; a violation there is
        one of the whole run (``name`` is a claim at every instant, and the steps are the whole
        run's), a prefix that holds decides nothing. A prefix already run is reused when it
        reached as far or was violated, so one example never gets two verdicts."""
        key = (scenario, name)
        known = self.prefixed.get(key)
        if known is not None and (known[1].violated or known[0] >= until):
            return known[1]
        _, judged = judged_run(self.audit, scenario, (name,), until)
        self.simulated.add(scenario)
        verdict = judged[name]
        if verdict.violated:
            self.tallies[name].judge(scenario, None, verdict)
        self.prefixed[key] = (until, replace(verdict, series=None))
        return self.prefixed[key][1]

    def evaluate(
        self, scenario: Scenario, states: SampledStates | None
    ) -> tuple[dict[str, Verdict], Trace | None]:
        """Every property's verdict on an example (cached), and its trace if it was run now."""
        verdicts: dict[str, Verdict] = {}
        trace = None
        new = False
        if self.trace_names:
            if scenario not in self.traced:
                trace, found = judged_run(self.audit, scenario, self.trace_names)
                new = True
                self.simulated.add(scenario)
                self.traced[scenario] = self.count(found, scenario, None)
            verdicts.update(self.traced[scenario])
        if states is not None:
            key = (scenario, states.t.tobytes() + states.y.tobytes())
            if key not in self.sampled:
                new = True
                found = judged_states(self.audit, scenario, states, self.state_names)
                self.sampled[key] = self.count(found, scenario, states)
                self.visited.append((scenario, states))
            verdicts.update(self.sampled[key])
        if new and self.progress is not None:
            self.progress(self.phase, self.distinct(), self._margins())
        return verdicts, trace

    def stepping(self, label: str, t: float) -> None:
        """Progress of a re-check, at most once a second."""
        now = time.perf_counter()
        if self.progress is None or now - self.shown < 1.0:
            return
        self.shown = now
        what = f"{label} at t = {t:.4g} of {self.base.horizon:g} s"
        self.progress(what, self.distinct(), self._margins())

    def search(self, name: str) -> None:
        """``name``'s Hypothesis search: target small margins, shrink and record a violation."""

        @settings(
            max_examples=self.examples,
            database=None,
            deadline=None,
            report_multiple_bugs=False,
            phases=self.phases,
            suppress_health_check=list(HealthCheck),
            print_blob=False,
        )
        @hypothesis.seed(self.seed)
        @given(st.data())
        def body(data: st.DataObject) -> None:
            drawn: list[Scenario] = []
            try:
                example(data, drawn)
            except Exception as error:
                # An interrupt inside a compiled call is numba's SystemError: not a failing
                # example for Hypothesis to shrink, but the end of the search.
                if interrupted_by(error):
                    raise KeyboardInterrupt from error
                # The compiled kernel's own errors (a division by zero, a math domain error)
                # at a valid scenario, while its states were drawn: a defect of the harness
                # about that scenario, not a failing example.
                if not drawn or not isinstance(error, ArithmeticError | ValueError):
                    raise
                if isinstance(error, ScenarioError):
                    raise
                self.audit.flag(drawn[0], f"drawing its states: {harness_failure(error)}")

        def example(data: st.DataObject, drawn: list[Scenario]) -> None:
            scenario = data.draw(self.strategy[name], label="scenario")
            drawn.append(scenario)
            states = (
                data.draw(sampled_states(scenario, properties.kernel_alpha), label="states")
                if self.state_names
                else None
            )
            final = current_build_context().is_final
            latest = self.latest
            until = 2.0 * latest[name] + PREFIX_SLACK if name in latest else math.inf
            if not final and until < scenario.horizon and scenario not in self.traced:
                verdict, trace = self.on_prefix(scenario, name, until), None
            else:
                verdicts, trace = self.evaluate(scenario, states)
                verdict = verdicts[name]
            # Hypothesis maximises a target: steer toward small margins, i.e. near-violations.
            hypothesis.target(_clip(-verdict.margin), label=name)
            if not verdict.violated:
                return
            if name in catalog.INSTANT_PROPERTIES and math.isfinite(verdict.time):
                latest[name] = verdict.time
            if final:
                self.phase = f"re-checking {name}"
                own = states if name in catalog.STATE_PROPERTIES else None
                found = _record(
                    name,
                    self.base,
                    scenario,
                    verdict,
                    trace,
                    own,
                    self.out,
                    self.shrink,
                    self.stepping,
                    self.audit,
                )
                tally = self.tallies[name]
                tally.counterexample = found
                tally.checked.append(found)
                tally.recorded = time.perf_counter()
                raise Violation(f"{name} violated; counterexample {found.json}, {found.recording}")
            self.phase = f"shrinking {name}" if self.shrink else self.phase
            raise Violation(f"{name} violated")

        self.phase = f"searching {name}"
        self.tallies[name].started = True
        with contextlib.suppress(Violation):
            body()
        self.tallies[name].searched = True

    def summary(self) -> CheckSummary:
        """What the check has found so far."""
        drawn = self.drawn
        figures = {n: p.to_json() for n, p in drawn.properties.items()} if drawn else {}
        results = {
            name: PropertyResult(
                name,
                catalog.CLAIMS[name],
                property_status(name, tally, figures.get(name), self.audit),
                tally.examples,
                tally.min_margin,
                tally.counterexample,
                tally.violations,
                tuple(tally.checked),
                tally.examples - tally.held - tally.untestable - tally.violated,
                _since(self.start, tally.first_violation),
                _since(self.start, tally.recorded),
                figures.get(name),
            )
            for name, tally in self.tallies.items()
        }
        searched = self.simulated | {s for s, _ in self.sampled}
        extra: dict[str, Any] = {
            "design": self.base.design,
            "versions": versions(),
            "audit": self.audit.to_json(),
            "coverage": {"search": _guarded(lambda: coverage(searched))},
        }
        visited = self.visited
        if visited:
            extra["coverage"]["search_states"] = _guarded(lambda: state_coverage(visited))
        if drawn:
            extra["iid"] = drawn.to_json()
            extra["coverage"]["iid"] = _guarded(lambda: coverage(drawn.scenarios))
            if drawn.states:
                pairs = zip(drawn.scenarios, drawn.states, strict=True)
                extra["coverage"]["iid_states"] = _guarded(lambda: state_coverage(pairs))
        return CheckSummary(
            self.scenario_name,
            self.law,
            self.seed,
            self.distinct(),
            self.examples,
            time.perf_counter() - self.start,
            results,
            self.state,
            extra,
        )

    def _drawing(self, i: int, n: int) -> None:
        if self.progress is not None and (i == n or i % 10 == 0):
            self.progress(f"i.i.d. phase: {i} of {n} draws", self.distinct(), self._margins())

    def run(self) -> CheckSummary:
        """The searches, the i.i.d. phase, the re-checks; the summary (see :func:`run_check`)."""
        self.start = time.perf_counter()
        tallies = self.tallies
        try:
            with _without_local_constants():
                for name in self.names:
                    confirmed = any(c.confirmed for t in tallies.values() for c in t.checked)
                    if self.stop_at_first and (confirmed or self.audit.disagrees):
                        break
                    self.search(name)
                    if self.on_update is not None:
                        self.on_update(self.summary())
            if self.iid:
                self.drawn = _iid_phase(
                    self.base, self.law, self.iid, self.seed, tallies, self._drawing, self.audit
                )
            # Violations other searches came across, and those the shrunk example did not
            # settle: none once the audit found the fast path unfaithful, when every status that
            # rests on it is a harness defect whatever a re-check says.
            for name, tally in tallies.items() if not self.audit.disagrees else ():
                self.phase = f"re-checking {name}"
                if self.progress is not None and tally.seen:
                    self.progress(self.phase, self.distinct(), self._margins())
                _recheck(
                    tally,
                    name,
                    self.base,
                    self.out,
                    self.recheck_limit,
                    self.stepping,
                    self.audit,
                )
        except KeyboardInterrupt:
            self.state = "interrupted"
        except Exception as error:
            if not interrupted_by(error):
                # What was found until then reaches the caller's summary before the error does.
                if self.on_update is not None:
                    self.on_update(self.summary())
                raise
            self.state = "interrupted"
        return self.summary()
