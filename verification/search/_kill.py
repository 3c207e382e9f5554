"""The kill campaign: the search run on every planted defect, each of which must be caught.

A mutant of the controller (:data:`verification.fastpath.MUTANTS`) and a design whose barrier
can be crossed (:data:`verification.fastpath.CROSSABLE_DESIGNS`) must be found ``violated`` by
some property; a defect planted in the fast path alone
(:data:`verification.fastpath.HARNESS_DEFECTS`) must come out ``harness defect``, never
``violated`` nor ``holds``; a planted false claim of the proofs
(:data:`verification.proofs.PLANTED_CLAIMS`) must come out ``refuted`` at a certified
counter-point; and an interrupt, wherever it lands in a check, must end it with exit 130 and an
interrupted summary. :func:`kill_mutants` tries each and returns a :class:`KillTable`, one
:class:`KillRow` per planted defect.
"""

from __future__ import annotations

import json
import subprocess
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from verification import catalog
from verification.catalog import UNDECIDED

if TYPE_CHECKING:
    from verification.search._results import CheckSummary

#: The properties the searches check by default: ``region`` fails for the correct controller
#: too (the limits (41) are not the ellipse), so it cannot tell a mutant from the controller it
#: mutates.
MUTANT_PROPERTIES = tuple(p for p in catalog.PROPERTIES if p != "region")

#: When :func:`kill_mutants` interrupts a check of the printed law, in s after its start: in
#: its searches and in its re-checks (whose DOP853 runs inside one compiled call).
INTERRUPT_DELAYS = (1.5, 2.5, 3.5)


@dataclass(frozen=True)
class KillRow:
    """One planted defect.

    It holds its name, the outcome that catches it, what was found (``SURVIVED`` or ``MISSED: ...``
    when it was not caught), and what the defect is.
    """

    name: str
    expected: str
    found: str
    defect: str
    killed: bool


@dataclass(frozen=True)
class KillTable:
    """What :func:`kill_mutants` found.

    It holds one row per planted defect, in the order tried, and the searches' budget, seed and the
    campaign's duration.
    """

    rows: tuple[KillRow, ...]
    examples: int
    seed: int
    seconds: float

    @property
    def killed(self) -> int:
        """How many planted defects were caught."""
        return sum(row.killed for row in self.rows)

    @property
    def total(self) -> int:
        """How many defects were planted."""
        return len(self.rows)


def kill_mutants(
    out: Path,
    *,
    examples: int,
    seed: int,
    names: Sequence[str] = MUTANT_PROPERTIES,
    scenarios: Sequence[str] | None = None,
    progress: Callable[[int, int, str, str], None] | None = None,
) -> KillTable:
    """Run the search on each planted defect until its first violation, without shrinking.

    Parameters
    ----------
    out
        Folder for the searches' results, one subfolder per defect.
    examples, seed
        Budget per defect and scenario, and seed, of each search.
    names
        The properties searched.
    scenarios
        Base scenarios to try, in order (a mutant is caught on the first that finds it);
        default: every paper scenario. Harness defects and interrupts use the first.
    progress
        Called as each defect is done with its index (from 1), the number of defects, its
        short name and what was found.

    Returns
    -------
    KillTable
        One row per defect: mutants and crossable designs, harness defects, planted false
        claims of the proofs, then interrupts.
    """
    from controller import SCENARIOS
    from controller.designs import DEFAULT
    from verification import fastpath as mutants
    from verification.proofs import PLANTED_CLAIMS, refute_planted
    from verification.search._check import run_check

    # One piece: the three kinds of defect share the searches' settings and the count.
    start = time.perf_counter()
    bases = list(scenarios or SCENARIOS)
    crossable = mutants.CROSSABLE_DESIGNS
    total = len(mutants.MUTANTS) + len(crossable) + len(mutants.HARNESS_DEFECTS)
    total += len(PLANTED_CLAIMS) + 1
    rows: list[KillRow] = []

    def done(label: str, found: str) -> None:
        if progress is not None:
            progress(len(rows), total, label, found)

    def search(scenario: str, law: str, folder: Path, design: str | None = None) -> CheckSummary:
        return run_check(
            SCENARIOS[scenario].make(law=law, design=design or DEFAULT),
            scenario_name=scenario,
            law=law,
            examples=examples,
            seed=seed,
            out=folder,
            names=tuple(names),
            shrink=False,
            stop_at_first=True,
        )

    # A mutant of the controller, a law or a design whose barrier can be crossed, must be
    # found violated by some property.
    planted: list[tuple[str, str, str | None, str]] = [
        (m.name, m.law, None, m.defect) for m in mutants.MUTANTS
    ]
    planted += [(d.name, mutants.BASE_LAW, d.name, d.summary) for d in crossable]
    for name, law, design, what in planted:
        caught = ""
        for scenario in bases:
            summary = search(scenario, law, out / name, design)
            found = [n for n, r in summary.properties.items() if r.status == "violated"]
            if found:
                caught = f"{', '.join(found)} on {scenario} ({summary.examples} examples)"
                break
        rows.append(KillRow(name, "violated", caught or "SURVIVED", what, bool(caught)))
        done(name, caught or "survived")
    # A defect of the fast path alone must be a harness defect: never violated, never holds.
    for defect in mutants.HARNESS_DEFECTS:
        scenario = bases[0]
        summary = search(scenario, defect.planted_law, out / f"harness-{defect.name}")
        statuses = {n: r.status for n, r in summary.properties.items()}
        wrong = [f"{n} {s}" for n, s in statuses.items() if s in ("violated", "holds")]
        defects = [n for n, s in statuses.items() if s == "harness defect"]
        ok = bool(defects) and not wrong
        caught = (
            f"{len(defects)} of {len(statuses)} on {scenario} ({summary.examples} examples)"
            if ok
            else "MISSED: " + (", ".join(wrong) or "no harness defect")
        )
        rows.append(KillRow(f"harness: {defect.name}", "harness defect", caught, defect.defect, ok))
        done(defect.name, caught)
    # A planted false claim must be refuted, at a counter-point whose ball excludes the claim.
    for claim in PLANTED_CLAIMS:
        refutation = refute_planted(claim)
        refuted = bool(refutation.refuted)
        outcome = refutation.found + (f" ({refutation.seconds:.1f} s)" if refuted else "")
        rows.append(KillRow(f"proof: {claim.name}", "refuted", outcome, claim.defect, refuted))
        done(claim.name, outcome)
    # An interrupt, wherever it lands in a check (its searches, a compiled call, a re-check),
    # ends it with exit 130 and an interrupted summary.
    caught = _interrupts(out / "interrupts")
    what = "SIGTERM or SIGINT during a check"
    rows.append(KillRow("interrupts", "exit 130", caught, what, caught.startswith("exit 130")))
    done("interrupts", caught)
    return KillTable(tuple(rows), examples, seed, time.perf_counter() - start)


def _interrupts(out: Path) -> str:
    """Interrupt a check at :data:`INTERRUPT_DELAYS`, alternately by SIGTERM and SIGINT.

    It returns ``exit 130 ...`` when each ended with exit 130 and an interrupted summary (or
    finished before its signal), else what went wrong.
    """
    import signal

    command = [sys.executable, "-m", "verification", "check", "--law", "paper"]
    stopped = 0
    for i, delay in enumerate(INTERRUPT_DELAYS):
        folder = out / f"after-{delay:g}s"
        process = subprocess.Popen(
            [*command, "--examples", "40", "--out", str(folder)],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        time.sleep(delay)
        process.send_signal(signal.SIGTERM if i % 2 == 0 else signal.SIGINT)
        code = process.wait(timeout=300)
        if code in (0, 1, UNDECIDED):  # it finished before the signal
            continue
        try:
            state = json.loads((folder / "summary.json").read_text())["state"]
        except (OSError, ValueError, KeyError):
            state = "no summary"
        if code != 130 or state != "interrupted":
            return f"MISSED: exit {code}, {state} after {delay:g} s"
        stopped += 1
    if not stopped:
        return "NOT EXERCISED: every check finished before its signal"
    return f"exit 130 and an interrupted summary, {stopped} of {len(INTERRUPT_DELAYS)} stops"
