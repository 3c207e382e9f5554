"""Persistence: a re-checked violation, written as its recording and its JSON.

:func:`record` re-checks one violation a search found (is it an artifact of the fast path's
integrator? is the fast path faithful to ``controller/``?) and writes ``<property>-<hash>.rrd``
and ``.json`` beside the summary; :class:`Shown` is what the recording shows and
:func:`write_shown` writes it; :func:`recheck_worst` records the worst violations a search saw but
did not shrink. :func:`amend` writes a later faithfulness answer (``replay
--independent``) into a counterexample's JSON and the summary that lists it.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import json
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from controller import Scenario
from verification import properties, rechecks, recordings
from verification.files import write_atomic
from verification.panel import Panel, scenario_changes
from verification.properties import Verdict, stl
from verification.rechecks import PREFIX_SLACK, Audit, harness_failure, interrupted_by
from verification.scenarios import SampledStates
from verification.search._results import Counterexample
from verification.search._status import Tally
from verification.simulation import Trace, simulate


def _stem(name: str, scenario: Scenario, states: SampledStates | None) -> str:
    """``<property>-<hash>``, the hash over the scenario and the sampled states, if any."""
    text = json.dumps(rechecks.scenario_to_json(scenario), sort_keys=True).encode()
    if states is not None:
        text += states.t.tobytes() + states.y.tobytes()
    return f"{name}-{hashlib.sha256(text).hexdigest()[:10]}"


def record(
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

    ``trace`` is the fast path's run of ``scenario`` when the search has it (the recording shows
    it unless a re-check ran), ``states`` the sampled states of a state property's violation,
    ``shrunk`` whether the search shrank it. ``on_step`` is told which re-check runs and how far
    it got in simulated time. Where the ``audit`` already found the fast path unfaithful, that
    answers the faithfulness question and ``controller/`` is not run again.
    """
    confirmation, confirming, faithful = _rechecked(name, scenario, verdict, states, on_step, audit)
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
        outcome=rechecks.outcome_of(confirmation, faithful),
        confirmation=shown.confirmation_text,
        faithfulness=shown.faithfulness_text,
        recording=recording.name,
        json=json_path.name,
        shrunk=shrunk,
        kind=shown.kind,
        what_happened=shown.happened,
    )


def recheck_worst(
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
        found = record(name, base, scenario, verdict, None, states, out, False, on_step, audit)
        done.add(found.json)
        tally.checked.append(found)
        if tally.counterexample is None or (found.confirmed and not tally.counterexample.confirmed):
            tally.counterexample = found


def _rechecked(
    name: str,
    scenario: Scenario,
    verdict: Verdict,
    states: SampledStates | None,
    on_step: Callable[[str, float], None] | None,
    audit: Audit | None,
) -> tuple[rechecks.Confirmation, Trace | None, rechecks.Faithfulness]:
    """Both re-checks of a violation.

    They are the artifact re-check's confirmation and run, and the faithfulness answer (the audit's,
    when it already found the fast path unfaithful).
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
            requirement=verdict.requirement,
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
                requirement=verdict.requirement,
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
        return (
            confirmation,
            None,
            rechecks.Faithfulness("disagrees", "the harness's own run", reason),
        )
    return confirmation, confirming, faithful


@dataclass(frozen=True)
class Shown:
    """A re-checked violation, as its recording shows it.

    It holds the run (the re-check's, when there is one), what happened, and both re-checks in
    words.
    """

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
        """The run the recording shows and the verdict on it.

        For a state property, the verdict has every sampled state's margin.
        """
        if self.confirming is not None:
            verdict = properties.trace_verdict(self.confirming, self.name, self.verdict.requirement)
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
    """Write the recording of a re-checked violation to ``path`` (atomically).

    ``base`` is the scenario the search varied, whose changes the verdict panel lists.
    """
    described = rechecks.scenario_to_json(shown.scenario)
    panel = Panel(
        claim=stl.claim_of(shown.name, shown.verdict.requirement),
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
    """Write a later answer to 'is the fast path faithful?' into a counterexample's JSON.

    It also goes into the ``summary.json`` beside it, if that summary lists it.

    A disagreement turns the violation's outcome into ``disagreement`` and its property's status
    into ``harness defect``, whatever the search concluded before.
    """
    written = json.loads(record_path.read_text())
    written["faithfulness"] = dataclasses.asdict(faithful)
    if faithful.verdict == "disagrees":
        written["outcome"], written["confirmed"] = "disagreement", False
    write_atomic(record_path, (json.dumps(written, indent=2, allow_nan=True) + "\n").encode())
    summary_path = record_path.parent / "summary.json"
    if not summary_path.is_file():
        return
    summary = json.loads(summary_path.read_text())
    entry = summary.get("properties", {}).get(written.get("property"))
    if not isinstance(entry, dict):
        return
    text = f"{faithful.verdict} ({faithful.method}): {faithful.detail}"
    for checked in entry.get("checked", []):
        if checked.get("json") == record_path.name:
            checked["outcome"] = written["outcome"]
            if entry.get("json") == record_path.name:
                entry.update(
                    faithfulness=text, outcome=written["outcome"], confirmed=written["confirmed"]
                )
            if written["outcome"] == "disagreement":
                entry["status"] = "harness defect"
            write_atomic(summary_path, (json.dumps(summary, indent=2) + "\n").encode())
            return
