"""The verdicts a check's searches share: every example judged once, on every property.

All searches use one seed and so draw many examples in common; :class:`Verdicts` caches each
example's verdicts (trace verdicts by scenario, state verdicts by scenario and sampled states)
and counts each in its property's :class:`~verification.search._status.Tally` the first time,
whichever search drew it.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace

from controller import Scenario
from verification import catalog
from verification.properties import Verdict, stl
from verification.rechecks import Audit, judged_run, judged_states
from verification.scenarios import SampledStates
from verification.search._status import Tally
from verification.simulation import Trace


class Verdicts:
    """The verdicts of one check's examples, cached, and counted in ``tallies``.

    ``on_new`` is called after each example judged for the first time (the progress display).
    """

    def __init__(
        self,
        names: tuple[str, ...],
        tallies: dict[str, Tally],
        audit: Audit,
        on_new: Callable[[], None] | None = None,
        requirements: tuple[stl.Requirement, ...] = (),
    ) -> None:
        self.tallies, self.audit, self.on_new = tallies, audit, on_new
        self.requirements = requirements
        self.trace_names = tuple(n for n in names if n not in catalog.STATE_PROPERTIES)
        self.state_names = tuple(n for n in names if n in catalog.STATE_PROPERTIES)
        # Trace verdicts depend on the scenario alone, state verdicts on the sampled states too.
        self.traced: dict[Scenario, dict[str, Verdict]] = {}
        self.prefixed: dict[tuple[Scenario, str], tuple[float, Verdict]] = {}
        self.simulated: set[Scenario] = set()  # on the whole horizon or on a prefix
        self.sampled: dict[tuple[Scenario, bytes], dict[str, Verdict]] = {}
        self.visited: list[tuple[Scenario, SampledStates]] = []  # the states judged, for coverage

    def distinct(self) -> int:
        """Distinct examples judged so far.

        They are simulated scenarios, or sampled (scenario, states).
        """
        return max(len(self.simulated), len(self.sampled))

    def scenarios(self) -> set[Scenario]:
        """Every scenario judged, on a trace or at sampled states."""
        return self.simulated | {s for s, _ in self.sampled}

    def count(
        self, verdicts: dict[str, Verdict], scenario: Scenario, states: SampledStates | None
    ) -> dict[str, Verdict]:
        """Tally one example's verdicts; what is kept of them (without their series)."""
        for name, verdict in verdicts.items():
            self.tallies[name].judge(scenario, states, verdict)
        return {n: replace(v, series=None) for n, v in verdicts.items()}

    def on_prefix(self, scenario: Scenario, name: str, until: float) -> Verdict:
        """``name``'s verdict on the run's first steps, up to ``until``.

        A violation there is one of the whole run (``name`` is a claim at every instant, and the
        steps are the whole run's); a prefix that holds decides nothing. A prefix already run is
        reused when it reached as far or was violated, so one example never gets two verdicts.
        """
        key = (scenario, name)
        known = self.prefixed.get(key)
        if known is not None and (known[1].violated or known[0] >= until):
            return known[1]
        _, judged = judged_run(self.audit, scenario, (name,), until, self.requirements)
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
                trace, found = judged_run(
                    self.audit, scenario, self.trace_names, requirements=self.requirements
                )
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
        if new and self.on_new is not None:
            self.on_new()
        return verdicts, trace
