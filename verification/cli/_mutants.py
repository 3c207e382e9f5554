"""``mutants``: the search run on every planted defect, and the kill rate."""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING

from verification.catalog import UNDECIDED

from verification import catalog
from verification.cli._options import (
    DEFAULT_DESIGN,
    _known_scenarios,
    _positive_int,
    _property_names,
    _writable,
)

if TYPE_CHECKING:
    from verification.search import CheckSummary


MUTANT_PROPERTIES = tuple(p for p in catalog.PROPERTIES if p != "region")


def _mutants(args: argparse.Namespace) -> int:
    from verification.search import run_check

    from verification import fastpath as mutants

    # region fails for the correct controller too (the limits (41) are not the ellipse), so it
    # cannot tell a mutant from the controller it mutates.
    names = _property_names(args.properties or [",".join(MUTANT_PROPERTIES)])
    out = _writable(Path(args.out))
    rows, killed = [], 0
    start = time.perf_counter()
    crossable = mutants.CROSSABLE_DESIGNS
    total = len(mutants.MUTANTS) + len(crossable) + len(mutants.HARNESS_DEFECTS) + 1

    def search(scenario: str, law: str, folder: Path, design: str | None = None) -> CheckSummary:
        return run_check(
            _known_scenarios()[scenario].make(law=law, design=design or DEFAULT_DESIGN),
            scenario_name=scenario,
            law=law,
            examples=args.examples,
            seed=args.seed,
            out=folder,
            names=names,
            shrink=False,
            stop_at_first=True,
        )

    # A mutant of the controller, a law or a design whose barrier can be crossed, must be
    # found violated by some property.
    planted: list[tuple[str, str, str | None, str]] = [
        (m.name, m.law, None, m.defect) for m in mutants.MUTANTS
    ]
    planted += [(d.name, mutants.BASE_LAW, d.name, d.summary) for d in crossable]
    for i, (name, law, design, what) in enumerate(planted, 1):
        caught = ""
        for scenario in args.scenario or list(_known_scenarios()):
            summary = search(scenario, law, out / name, design)
            found = [n for n, r in summary.properties.items() if r.status == "violated"]
            if found:
                caught = f"{', '.join(found)} on {scenario} ({summary.examples} examples)"
                break
        killed += bool(caught)
        rows.append((name, "violated", caught or "SURVIVED", what))
        print(f"[{i}/{total}] {name}: {caught or 'survived'}", file=sys.stderr)
    # A defect of the fast path alone must be a harness defect: never violated, never holds.
    for i, defect in enumerate(mutants.HARNESS_DEFECTS, len(planted) + 1):
        scenario = (args.scenario or list(_known_scenarios()))[0]
        with mutants.planted(defect):
            summary = search(scenario, defect.law, out / f"harness-{defect.name}")
        statuses = {n: r.status for n, r in summary.properties.items()}
        wrong = [f"{n} {s}" for n, s in statuses.items() if s in ("violated", "holds")]
        defects = [n for n, s in statuses.items() if s == "harness defect"]
        ok = bool(defects) and not wrong
        caught = (
            f"{len(defects)} of {len(statuses)} on {scenario} ({summary.examples} examples)"
            if ok
            else "MISSED: " + (", ".join(wrong) or "no harness defect")
        )
        killed += ok
        rows.append((f"harness: {defect.name}", "harness defect", caught, defect.defect))
        print(f"[{i}/{total}] {defect.name}: {caught}", file=sys.stderr)
    # An interrupt, wherever it lands in a check (its searches, a compiled call, a re-check),
    # ends it with exit 130 and an interrupted summary.
    caught = _interrupts(out / "interrupts")
    killed += caught.startswith("exit 130")
    rows.append(("interrupts", "exit 130", caught, "SIGTERM or SIGINT during a check"))
    print(f"[{total}/{total}] interrupts: {caught}", file=sys.stderr)
    print(f"{'planted defect':<32} {'expected':<15} {'found':<48} defect")
    for name, expected, caught, what in rows:
        print(f"{name:<32} {expected:<15} {caught:<48} {what}")
    print(
        f"kill rate: {killed}/{total} = {100 * killed / total:.0f} % "
        f"({args.examples} examples per search, seed {args.seed}, "
        f"{time.perf_counter() - start:.0f} s)"
    )
    return 0 if killed == total else 4


#: When ``mutants`` interrupts a check of the printed law, in s after its start: in its
#: searches and in its re-checks (whose DOP853 runs inside one compiled call).
INTERRUPT_DELAYS = (1.5, 2.5, 3.5)


def _interrupts(out: Path) -> str:
    """Interrupt a check at :data:`INTERRUPT_DELAYS`, alternately by SIGTERM and SIGINT:
    ``exit 130 ...`` when each ended with exit 130 and an interrupted summary (or finished
    before its signal), else what went wrong."""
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


def _mutants_arguments(mutants_: argparse.ArgumentParser) -> None:
    mutants_.add_argument(
        "--examples", type=_positive_int, default=100, help="budget per mutant and scenario"
    )
    mutants_.add_argument("--seed", type=int, default=0, help="seed of the searches")
    mutants_.add_argument(
        "--scenario", action="append", choices=sorted(_known_scenarios()), help="bases to try"
    )
    mutants_.add_argument(
        "--properties", action="append", metavar="NAMES", help="comma-separated subset"
    )
    mutants_.add_argument(
        "--out", type=Path, default=Path("out/mutants"), help="folder for the results"
    )
