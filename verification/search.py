"""Search: Hypothesis looks for scenarios that break the claims, shrinks them, and we record them.

Each example draws a valid scenario around a base, simulates it on the fast path, checks every
selected property, and steers the search with ``hypothesis.target`` on each margin. An example
that violates some properties fails with an exception specific to that set of properties, so
that Hypothesis shrinks each distinct failure on its own. On the final replay of each minimal
failing example, and only then, every violated property is confirmed with an independent
integrator and written as ``<property>-<hash>.rrd`` and ``.json`` in the output folder.
"""

from __future__ import annotations

import hashlib
import json
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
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


@dataclass(frozen=True)
class PropertyResult:
    """What the search found for one property.

    ``status`` is ``holds`` (no violation seen), ``violated`` (a confirmed counterexample) or
    ``spurious-only`` (violations were seen, and the minimal one was a numerical artifact).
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


def _exception_for(
    names: tuple[str, ...], cache: dict[tuple[str, ...], type[Violation]]
) -> type[Violation]:
    """One exception class per set of violated properties, so Hypothesis shrinks each apart."""
    if names not in cache:
        cache[names] = type("Violation_" + "_".join(names), (Violation,), {})
    return cache[names]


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
        confirmation=f"{confirmation.method}: margin {confirmation.margin:.4g}",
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

    Parameters
    ----------
    base
        The scenario the strategies vary and shrink toward.
    scenario_name, law
        Names for the summary; ``law`` is the adaptation law every example runs.
    examples
        Hypothesis's ``max_examples``.
    seed
        Seed of the search; the same seed gives the same examples.
    out
        Folder for the counterexample files.
    names
        The properties to check.
    progress
        Called after every example with the examples run and the smallest margins so far.
    shrink
        Whether to shrink failing examples before recording them.
    stop_at_first
        Stop at the first failure instead of looking for every distinct one.
    """
    tallies = {name: _Tally() for name in names}
    exceptions: dict[tuple[str, ...], type[Violation]] = {}
    trace_names = tuple(n for n in names if n in properties.TRACE_PROPERTIES)
    state_names = tuple(n for n in names if n in properties.STATE_PROPERTIES)
    count = 0
    phases = [Phase.explicit, Phase.reuse, Phase.generate, Phase.target] + (
        [Phase.shrink] if shrink else []
    )

    @settings(
        max_examples=examples,
        database=None,
        deadline=None,
        derandomize=False,
        report_multiple_bugs=not stop_at_first,
        phases=phases,
        suppress_health_check=list(HealthCheck),
        print_blob=False,
    )
    @hypothesis.seed(seed)
    @given(st.data())
    def body(data: st.DataObject) -> None:
        nonlocal count
        scenario = data.draw(scenarios(base, law), label="scenario")
        verdicts: dict[str, Verdict] = {}
        trace = simulate(scenario) if trace_names else None
        if trace is not None:
            verdicts.update(properties.check_trace(trace, trace_names))
        states = data.draw(sampled_states(scenario), label="states") if state_names else None
        if states is not None:
            verdicts.update(properties.check_states(scenario, states, state_names))
        final = current_build_context().is_final
        for name, verdict in verdicts.items():
            hypothesis.target(_clip(verdict.margin), label=name)
            if not final:
                tally = tallies[name]
                tally.examples += 1
                tally.min_margin = min(tally.min_margin, verdict.margin)
                tally.violations += verdict.violated
        if not final:
            count += 1
            if progress is not None:
                progress(count, {n: t.min_margin for n, t in tallies.items()})
        broken = tuple(name for name, verdict in verdicts.items() if verdict.violated)
        if not broken:
            return
        if final:
            for name in broken:
                if tallies[name].counterexample is None:
                    tallies[name].counterexample = _record(
                        name, scenario, verdicts[name], trace, states, out
                    )
            files = ", ".join(
                f"{n}: {tallies[n].counterexample.json}"  # type: ignore[union-attr]
                for n in broken
            )
            raise _exception_for(broken, exceptions)(f"violated {', '.join(broken)}; files {files}")
        raise _exception_for(broken, exceptions)(f"violated {', '.join(broken)}")

    start = time.perf_counter()
    try:
        body()
    except Violation:
        pass
    except BaseExceptionGroup as group:
        _, rest = group.split(Violation)
        if rest is not None:
            raise rest from None
    seconds = time.perf_counter() - start
    results = {}
    for name, tally in tallies.items():
        c = tally.counterexample
        if c is not None:
            status = "violated" if c.confirmed else "spurious-only"
        else:
            status = "unconfirmed" if tally.violations else "holds"
        results[name] = PropertyResult(
            name, properties.CLAIMS[name], status, tally.examples, tally.min_margin, c
        )
    return CheckSummary(scenario_name, law, seed, count, seconds, results)
