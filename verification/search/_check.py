"""Search: Hypothesis seeks scenarios that break the claims, shrinks them, and we record them.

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
import math
import time
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

import hypothesis
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import strategies as st
from hypothesis.control import current_build_context

from controller import Scenario, ScenarioError
from verification import catalog, properties
from verification.properties import Verdict, stl
from verification.rechecks import (
    PREFIX_SLACK,
    Audit,
    harness_failure,
    interrupted_by,
)
from verification.scenarios import SampledStates, sampled_states, scenarios
from verification.search._coverage import coverage, state_coverage
from verification.search._hypothesis import without_local_constants
from verification.search._persist import recheck_worst, record
from verification.search._results import CheckSummary, Counterexample, PropertyResult, versions
from verification.search._status import Tally, property_status
from verification.search._verdicts import Verdicts
from verification.simulation import Trace

if TYPE_CHECKING:
    from verification.iid import IidResult


class Violation(AssertionError):
    """An example broke one or more properties; the message names them and their files."""


def _guarded(describe: Callable[[], dict[str, Any]]) -> dict[str, Any]:
    """A part of the summary that must not take the summary down with it.

    It is what ``describe`` returns, or the error it raised (a summary is written whatever failed
    after a finding).
    """
    try:
        return describe()
    except Exception as error:  # any failure is reported in its place
        return {"error": f"{type(error).__name__}: {error}"}


def _since(start: float, moment: float | None) -> float | None:
    return None if moment is None else moment - start


def _clip(margin: float) -> float:
    return float(min(max(margin, -1e6), 1e6))


def _iid_phase(
    base: Scenario,
    law: str,
    n: int,
    seed: int,
    tallies: dict[str, Tally],
    progress: Callable[[int, int], None] | None,
    audit: Audit,
    requirements: tuple[stl.Requirement, ...],
) -> IidResult:
    """The i.i.d. phase (:mod:`verification.iid`), its violations fed into the tallies.

    A violation only this phase saw counts for its property like every other one: the
    property cannot be ``holds``, and the violation is re-checked with the searches' others.
    """
    from verification.iid import run_iid

    result = run_iid(base, law, n, seed, tuple(tallies), progress, audit, requirements)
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
    requirements: tuple[stl.Requirement, ...] = (),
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
        The properties to check: built-in ones, and the names of ``requirements``.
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
    requirements
        STL requirements checked as trace properties beside the built-in ones (each named in
        ``names``): they travel with the check, to every re-check and recording.

    Raises
    ------
    RequirementError
        For a requirement that cannot be checked (:func:`verification.properties.stl.checked`)
        or a name in ``names`` that is neither a property nor a requirement, before any search.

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
        requirements=requirements,
    ).run()


class Check:
    """One check in progress (:func:`run_check`).

    It holds a Hypothesis search per property around one base, the verdicts they share (every
    example judged once, on every property), the tallies and the audit, then the i.i.d. phase and
    the re-checks of what was left unconfirmed.
    """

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
        requirements: tuple[stl.Requirement, ...] = (),
    ) -> None:
        from verification.fastpath import fast_path

        given = stl.checked(requirements, base.horizon)
        unknown = [n for n in names if n not in catalog.PROPERTIES and n not in given]
        if unknown:
            raise stl.RequirementError(
                "property", f"{', '.join(unknown)}: neither a property nor a requirement given"
            )
        self.requirements = {r.name: r for r in requirements}

        # Refuses, before any search, a scenario the fast path cannot run, and writes a
        # plug-in design's fast path.
        fast_path(base)
        self.base, self.scenario_name, self.law = base, scenario_name, law
        self.examples, self.seed, self.out, self.names = examples, seed, out, names
        self.progress, self.shrink, self.stop_at_first = progress, shrink, stop_at_first
        self.recheck_limit, self.on_update, self.iid = recheck_limit, on_update, iid
        self.tallies = {name: Tally() for name in names}
        self.audit = Audit()
        self.verdicts = Verdicts(
            names, self.tallies, self.audit, self._judged, tuple(self.requirements.values())
        )
        # The latest violation time of each instant-wise property's search: its shrink target.
        self.latest: dict[str, float] = {}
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
        """Distinct examples judged so far (:meth:`Verdicts.distinct`)."""
        return self.verdicts.distinct()

    def _margins(self) -> dict[str, float]:
        return {n: t.min_margin for n, t in self.tallies.items()}

    def _judged(self) -> None:
        if self.progress is not None:
            self.progress(self.phase, self.distinct(), self._margins())

    def stepping(self, label: str, t: float) -> None:
        """Progress of a re-check, at most once a second."""
        now = time.perf_counter()
        if self.progress is None or now - self.shown < 1.0:
            return
        self.shown = now
        what = f"{label} at t = {t:.4g} of {self.base.horizon:g} s"
        self.progress(what, self.distinct(), self._margins())

    def search(self, name: str) -> None:
        """``name``'s Hypothesis search: target small margins, shrink, record a violation."""
        self.phase = f"searching {name}"
        self.tallies[name].started = True
        with contextlib.suppress(Violation):
            self._hypothesis_test(name)()
        self.tallies[name].searched = True

    def _hypothesis_test(self, name: str) -> Callable[[], None]:
        """The Hypothesis test that is ``name``'s search: :meth:`_example` on each draw.

        The errors a valid scenario's drawing can raise are flagged in the audit rather than shrunk.
        """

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
                self._example(name, data, drawn)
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

        return body

    def _example(self, name: str, data: st.DataObject, drawn: list[Scenario]) -> None:
        """One example of ``name``'s search.

        It draws the example (into ``drawn``), judges it (on a prefix while shrinking an
        instant-wise violation), steers the target, and raises :class:`Violation` on a violation,
        recording it on Hypothesis's final replay.
        """
        scenario = data.draw(self.strategy[name], label="scenario")
        drawn.append(scenario)
        states = (
            data.draw(sampled_states(scenario, properties.kernel_alpha), label="states")
            if self.verdicts.state_names
            else None
        )
        final = current_build_context().is_final
        latest = self.latest
        until = 2.0 * latest[name] + PREFIX_SLACK if name in latest else math.inf
        if not final and until < scenario.horizon and scenario not in self.verdicts.traced:
            verdict, trace = self.verdicts.on_prefix(scenario, name, until), None
        else:
            verdicts, trace = self.verdicts.evaluate(scenario, states)
            verdict = verdicts[name]
        # Hypothesis maximises a target: steer toward small margins, i.e. near-violations.
        hypothesis.target(_clip(-verdict.margin), label=name)
        if not verdict.violated:
            return
        if name in catalog.INSTANT_PROPERTIES and math.isfinite(verdict.time):
            latest[name] = verdict.time
        if final:
            own = states if name in catalog.STATE_PROPERTIES else None
            found = self._record(name, scenario, verdict, trace, own)
            raise Violation(f"{name} violated; counterexample {found.json}, {found.recording}")
        self.phase = f"shrinking {name}" if self.shrink else self.phase
        raise Violation(f"{name} violated")

    def _record(
        self,
        name: str,
        scenario: Scenario,
        verdict: Verdict,
        trace: Trace | None,
        states: SampledStates | None,
    ) -> Counterexample:
        """Re-check and record ``name``'s minimal example: its search's counterexample."""
        self.phase = f"re-checking {name}"
        found = record(
            name,
            self.base,
            scenario,
            verdict,
            trace,
            states,
            self.out,
            self.shrink,
            self.stepping,
            self.audit,
        )
        tally = self.tallies[name]
        tally.counterexample = found
        tally.checked.append(found)
        tally.recorded = time.perf_counter()
        return found

    def summary(self) -> CheckSummary:
        """What the check has found so far."""
        drawn = self.drawn
        figures = {n: p.to_json() for n, p in drawn.properties.items()} if drawn else {}
        results = {
            name: PropertyResult(
                name,
                stl.claim_of(name, self.requirements.get(name)),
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
        searched = self.verdicts.scenarios()
        extra: dict[str, Any] = {"design": self.base.design}
        if self.base.torque_limit is not None:  # absent without one: older summaries stay valid
            extra["torque_limit"] = list(self.base.torque_limit)
        extra |= {
            "versions": versions(),
            "audit": self.audit.to_json(),
            "coverage": {"search": _guarded(lambda: coverage(searched))},
        }
        visited = self.verdicts.visited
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
        """The searches, the i.i.d. phase, the re-checks; the summary.

        See :func:`run_check`.
        """
        self.start = time.perf_counter()
        tallies = self.tallies
        try:
            with without_local_constants():
                for name in self.names:
                    confirmed = any(c.confirmed for t in tallies.values() for c in t.checked)
                    if self.stop_at_first and (confirmed or self.audit.disagrees):
                        break
                    self.search(name)
                    if self.on_update is not None:
                        self.on_update(self.summary())
            if self.iid:
                self.drawn = _iid_phase(
                    self.base,
                    self.law,
                    self.iid,
                    self.seed,
                    tallies,
                    self._drawing,
                    self.audit,
                    tuple(self.requirements.values()),
                )
            # Violations other searches came across, and those the shrunk example did not
            # settle: none once the audit found the fast path unfaithful, when every status that
            # rests on it is a harness defect whatever a re-check says.
            for name, tally in tallies.items() if not self.audit.disagrees else ():
                self.phase = f"re-checking {name}"
                if self.progress is not None and tally.seen:
                    self.progress(self.phase, self.distinct(), self._margins())
                recheck_worst(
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
