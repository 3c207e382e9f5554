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
import hashlib
import json
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import hypothesis
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import strategies as st
from hypothesis.control import current_build_context

from controller import Scenario
from verification import counterexample, properties
from verification.properties import SampledStates, Verdict
from verification.recording import write_recording
from verification.simulation import Trace, simulate
from verification.strategies import sampled_states, scenarios


class Violation(AssertionError):
    """An example broke one or more properties; the message names them and their files."""


@dataclass(frozen=True)
class Counterexample:
    """A minimal failing example of one property, confirmed or not, and where it was saved."""

    property: str
    scenario: dict[str, Any]
    margin: float
    time: float
    detail: str
    confirmed: bool
    confirmation: str
    recording: str | None
    json: str


@dataclass
class _Tally:
    examples: int = 0
    min_margin: float = math.inf
    violations: int = 0
    counterexample: Counterexample | None = None
    worst: tuple[Scenario, SampledStates | None, Verdict] | None = None


@dataclass(frozen=True)
class PropertyResult:
    """What the search found for one property.

    ``status`` is ``holds`` (no violation seen), ``violated`` (a confirmed counterexample) or
    ``spurious-only`` (violations were seen, and the minimal one was a numerical artifact).
    A violation that only another property's search came across is recorded unshrunk.
    """

    name: str
    claim: str
    status: str
    examples: int
    min_margin: float
    counterexample: Counterexample | None


@dataclass(frozen=True)
class CheckSummary:
    """The outcome of one search."""

    scenario: str
    law: str
    seed: int
    examples: int
    seconds: float
    properties: dict[str, PropertyResult] = field(default_factory=dict)

    @property
    def violated(self) -> bool:
        """Whether any property has a confirmed counterexample."""
        return any(r.status == "violated" for r in self.properties.values())

    def to_json(self) -> dict[str, Any]:
        """The ``summary.json`` content."""
        out: dict[str, Any] = {
            "scenario": self.scenario,
            "law": self.law,
            "seed": self.seed,
            "examples": self.examples,
            "seconds": round(self.seconds, 3),
            "examples_per_second": round(self.examples / self.seconds, 2) if self.seconds else None,
            "properties": {},
        }
        for name, result in self.properties.items():
            entry: dict[str, Any] = {
                "claim": result.claim,
                "status": result.status,
                "examples": result.examples,
                "min_margin": result.min_margin if math.isfinite(result.min_margin) else None,
            }
            c = result.counterexample
            if c is not None:
                entry.update(
                    scenario=c.scenario,
                    recording=c.recording,
                    json=c.json,
                    confirmed=c.confirmed,
                    confirmation=c.confirmation,
                    margin=c.margin,
                    time=c.time if math.isfinite(c.time) else None,
                    detail=c.detail,
                )
            out["properties"][name] = entry
        return out


def _digest(scenario_json: dict[str, Any]) -> str:
    return hashlib.sha256(json.dumps(scenario_json, sort_keys=True).encode()).hexdigest()[:10]


def _record(
    name: str,
    scenario: Scenario,
    verdict: Verdict,
    trace: Trace | None,
    states: SampledStates | None,
    out: Path,
) -> Counterexample:
    """Confirm one violation and write its recording and JSON; return where they went."""
    confirmation, confirming = counterexample.confirm(scenario, name, states)
    described = counterexample.scenario_to_json(scenario)
    stem = f"{name}-{_digest(described)}"
    if confirming is not None:
        shown, shown_verdict = confirming, properties.check_trace(confirming, (name,))[name]
    else:
        shown, shown_verdict = trace if trace is not None else simulate(scenario), verdict
    recording = write_recording(out / f"{stem}.rrd", shown, shown_verdict, described)
    json_path = out / f"{stem}.json"
    counterexample.write_atomic(
        json_path,
        counterexample.counterexample_json(
            name, scenario, verdict, confirmation, states, recording
        ),
    )
    return Counterexample(
        property=name,
        scenario=described,
        margin=verdict.margin,
        time=verdict.time,
        detail=verdict.detail,
        confirmed=confirmation.confirmed,
        confirmation=(
            f"{confirmation.method}: margin {confirmation.margin:.4g}"
            + ("" if confirmation.confirmed else f" ({confirmation.detail})")
        ),
        recording=str(recording),
        json=str(json_path),
    )


def _clip(margin: float) -> float:
    return float(min(max(margin, -1e6), 1e6))


def run_check(
    base: Scenario,
    *,
    scenario_name: str,
    law: str,
    examples: int,
    seed: int,
    out: Path,
    names: tuple[str, ...] = properties.PROPERTIES,
    progress: Callable[[int, dict[str, float]], None] | None = None,
    shrink: bool = True,
    stop_at_first: bool = False,
) -> CheckSummary:
    """Search ``examples`` scenarios around ``base`` under ``law`` for violations of ``names``.

    One Hypothesis search per property, each shrinking its own first failure to a minimal
    example. All searches use the same seed, so they draw the same examples first; every
    example's verdicts on all properties are computed once and cached.

    Parameters
    ----------
    base
        The scenario the strategies vary and shrink toward.
    scenario_name, law
        Names for the summary; ``law`` is the adaptation law every example runs.
    examples
        Hypothesis's ``max_examples`` for each property's search.
    seed
        Seed of the search; the same seed gives the same examples.
    out
        Folder for the counterexample files.
    names
        The properties to check.
    progress
        Called after every new example with the examples run and the smallest margins so far.
    shrink
        Whether to shrink failing examples before recording them.
    stop_at_first
        Skip the remaining properties' searches once one has a confirmed counterexample.
    """
    tallies = {name: _Tally() for name in names}
    trace_names = tuple(n for n in names if n in properties.TRACE_PROPERTIES)
    state_names = tuple(n for n in names if n in properties.STATE_PROPERTIES)
    cache: dict[tuple[Scenario, bytes], tuple[dict[str, Verdict], Trace | None]] = {}
    phases = [Phase.explicit, Phase.reuse, Phase.generate, Phase.target]
    phases += [Phase.shrink] if shrink else []

    def evaluate(
        scenario: Scenario, states: SampledStates | None
    ) -> tuple[dict[str, Verdict], Trace | None]:
        key = (scenario, b"" if states is None else states.t.tobytes() + states.y.tobytes())
        if key not in cache:
            verdicts: dict[str, Verdict] = {}
            trace = simulate(scenario) if trace_names else None
            if trace is not None:
                verdicts.update(properties.check_trace(trace, trace_names))
            if states is not None:
                verdicts.update(properties.check_states(scenario, states, state_names))
            for name, verdict in verdicts.items():
                tally = tallies[name]
                tally.examples += 1
                if verdict.violated and verdict.margin < tally.min_margin:
                    tally.worst = (scenario, states, replace(verdict, series=None))
                tally.min_margin = min(tally.min_margin, verdict.margin)
                tally.violations += verdict.violated
            cache[key] = ({n: replace(v, series=None) for n, v in verdicts.items()}, None)
            if progress is not None:
                progress(len(cache), {n: t.min_margin for n, t in tallies.items()})
            return verdicts, trace
        return cache[key]

    def search(name: str) -> None:
        @settings(
            max_examples=examples,
            database=None,
            deadline=None,
            report_multiple_bugs=False,
            phases=phases,
            suppress_health_check=list(HealthCheck),
            print_blob=False,
        )
        @hypothesis.seed(seed)
        @given(st.data())
        def body(data: st.DataObject) -> None:
            scenario = data.draw(scenarios(base, law), label="scenario")
            states = data.draw(sampled_states(scenario), label="states") if state_names else None
            verdicts, trace = evaluate(scenario, states)
            verdict = verdicts[name]
            hypothesis.target(_clip(verdict.margin), label=name)
            if not verdict.violated:
                return
            if current_build_context().is_final:
                found = _record(name, scenario, verdict, trace, states, out)
                tallies[name].counterexample = found
                raise Violation(f"{name} violated; counterexample {found.json}, {found.recording}")
            raise Violation(f"{name} violated")

        with contextlib.suppress(Violation):
            body()

    start = time.perf_counter()
    for name in names:
        search(name)
        tally = tallies[name]
        if tally.counterexample is None and tally.worst is not None:
            # Seen while another property's search explored, never by this one's: record the
            # worst such example as it is, unshrunk.
            scenario, states, verdict = tally.worst
            tally.counterexample = _record(name, scenario, verdict, None, states, out)
        found = tally.counterexample
        if stop_at_first and found is not None and found.confirmed:
            break
    seconds = time.perf_counter() - start
    results = {}
    for name, tally in tallies.items():
        c = tally.counterexample
        status = "holds" if c is None else ("violated" if c.confirmed else "spurious-only")
        results[name] = PropertyResult(
            name, properties.CLAIMS[name], status, tally.examples, tally.min_margin, c
        )
    return CheckSummary(scenario_name, law, seed, len(cache), seconds, results)
