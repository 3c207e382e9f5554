"""``check``: search around a base scenario for violations, and say what was found."""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import sys
import time
import traceback
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

from verification.catalog import UNDECIDED, UNDECIDED_STATUSES, verdict_exit
from verification.cli._options import (
    _all_laws,
    _base,
    _design_options,
    _horizon,
    _known_scenarios,
    _non_negative_int,
    _positive_int,
    _property_names,
    _requirements,
    _UsageError,
    _writable,
)
from verification.files import FolderBusy, exclusive, write_atomic

if TYPE_CHECKING:
    from controller import Scenario
    from verification.search import CheckSummary


def _progress() -> Callable[[str, int, dict[str, float]], None]:
    """A progress line on stderr: the phase, examples so far, rate, and the smallest margin
    of the property the phase is about (margins of different properties are in different
    units, so the least of them all would name another property's)."""
    start = time.perf_counter()
    interactive = sys.stderr.isatty()
    last_time, last_phase = 0.0, ""

    def show(phase: str, count: int, margins: dict[str, float]) -> None:
        nonlocal last_time, last_phase
        now = time.perf_counter()
        if phase == last_phase and now - last_time < (0.2 if interactive else 5.0):
            return
        last_time, last_phase = now, phase
        line = f"{phase}: {count} examples ({count / max(now - start, 1e-9):.1f}/s)"
        about = phase.rpartition(" ")[2]
        if about in margins:
            line += f"; smallest margin of {about} so far: {margins[about]:.3g}"
        print(
            ("\r" + line).ljust(100) if interactive else line,
            end="" if interactive else "\n",
            file=sys.stderr,
            flush=True,
        )

    return show


def _table(summary: CheckSummary) -> str:
    lines = [
        f"{'property':<13} {'status':<14} {'examples':>8} {'judged':>7} {'violations':>10} "
        f"{'checked':>7} {'min margin':>11}  counterexample"
    ]
    for name, result in summary.properties.items():
        margin = f"{result.min_margin:.3g}" if math.isfinite(result.min_margin) else "-"
        where = result.counterexample.json if result.counterexample else ""
        judged = result.examples - result.inconclusive
        share = f"{judged / result.examples:.0%}" if result.examples else "-"
        lines.append(
            f"{name:<13} {result.status:<14} {result.examples:>8} {share:>7} "
            f"{result.violations:>10} {len(result.checked):>7} {margin:>11}  {where}"
        )
    if any(result.counterexample for result in summary.properties.values()):
        lines.append(MARGINS_NOTE)
    return "\n".join(lines)


#: Said under a table with counterexamples, whose margins (in the lines below it) differ.
MARGINS_NOTE = (
    "min margin: the least margin of every example run, shrinking included; a counterexample "
    "is the\nminimal example shrinking reached, and its own margin, below, is usually nearer 0."
)


def _check(args: argparse.Namespace) -> int:
    requirements = _requirements(args)
    # With requirements and no --properties, only the requirements are checked.
    names = _property_names(args.properties) if args.properties or not requirements else ()
    changes = {} if args.horizon is None else {"horizon": args.horizon}
    base = _base(args, args.scenario, **changes)
    if requirements:
        from verification.properties import stl

        names = (*names, *stl.checked(requirements, horizon=base.horizon))
    out = _writable(Path(args.out))
    try:
        with exclusive(out):
            try:
                return _run_check(args, base, names, out, tuple(requirements))
            except KeyboardInterrupt:
                _interrupted_before_any_summary(args, names, out, requirements)
                raise
    except FolderBusy as error:
        raise _UsageError(str(error)) from error


def _interrupted_before_any_summary(
    args: argparse.Namespace, names: tuple[str, ...], out: Path, requirements: list[Any]
) -> None:
    """Leave an ``interrupted`` summary of a check stopped before it wrote one.

    It was stopped while it loaded its modules or compiled its kernel; every property is ``not
    searched``.
    """
    path = out / "summary.json"
    if path.exists():
        return
    from verification.properties import stl
    from verification.search import CheckSummary, PropertyResult

    given = {r.name: r for r in requirements}
    results = {
        name: PropertyResult(
            name, stl.claim_of(name, given.get(name)), "not searched", 0, math.inf, None
        )
        for name in names
    }
    summary = CheckSummary(
        args.scenario, args.law, args.seed, 0, args.examples, 0.0, results, "interrupted"
    )
    write_atomic(path, (json.dumps(summary.to_json(), indent=2) + "\n").encode())


def _run_check(
    args: argparse.Namespace,
    base: Scenario,
    names: tuple[str, ...],
    out: Path,
    requirements: tuple[Any, ...] = (),
) -> int:
    summary_path = out / "summary.json"
    latest: list[CheckSummary] = []

    def save(summary: CheckSummary) -> None:
        latest[:] = [summary]
        write_atomic(summary_path, (json.dumps(summary.to_json(), indent=2) + "\n").encode())

    print(
        f"checking {', '.join(names)} on {args.scenario} under law {args.law}, design "
        f"{args.design}: "
        f"{args.examples} examples per property's search, seed {args.seed}",
        file=sys.stderr,
    )
    from verification.recordings import recordings_aside
    from verification.search import run_check  # looked up on the facade: the tests' seam

    try:
        with recordings_aside():  # loads Rerun beside the search, for its first recording
            summary = run_check(
                base,
                scenario_name=args.scenario,
                law=args.law,
                examples=args.examples,
                seed=args.seed,
                out=out,
                names=names,
                progress=_progress(),
                shrink=not args.no_shrink,
                on_update=lambda partial: save(dataclasses.replace(partial, state="running")),
                iid=args.iid,
                requirements=requirements,
            )
    except Exception:
        # Whatever failed, what was found until then stays, with the failure.
        if latest:
            extra = {**latest[0].extra, "crash": traceback.format_exc()}
            save(dataclasses.replace(latest[0], state="crashed", extra=extra))
        raise
    print(file=sys.stderr)
    save(summary)
    print(_table(summary))
    for name, result in summary.properties.items():
        found = result.counterexample
        if found is not None:
            said = f"{found.kind}: {found.what_happened}" if found.kind else found.what_happened
            print(f"{name}: {found.outcome.upper()}; {said}")
    print(
        f"summary: {summary_path} ({summary.examples} distinct examples in "
        f"{summary.seconds:.1f} s; state: {summary.state})"
    )
    statuses = {n: r.status for n, r in summary.properties.items()}
    code = verdict_exit(list(statuses.values()), summary.state == "interrupted")
    if code == 3:
        defects = [n for n, status in statuses.items() if status == "harness defect"]
        print(
            f"HARNESS DEFECT: the fast path and controller/ disagree on {', '.join(defects)}; "
            "this is a bug of the harness, not a finding about the paper (exit 3)",
            file=sys.stderr,
        )
    elif code == UNDECIDED:
        undecided = [f"{n} {s}" for n, s in statuses.items() if s in UNDECIDED_STATUSES]
        print(f"UNDECIDED: {', '.join(undecided)} (exit {UNDECIDED})", file=sys.stderr)
    return code


def _check_arguments(check: argparse.ArgumentParser) -> None:
    check.add_argument(
        "--scenario",
        default="paper-static",
        choices=sorted(_known_scenarios()),
        help="base scenario",
    )
    check.add_argument(
        "--law",
        default="paper",
        choices=sorted(_all_laws()),
        metavar="LAW",
        help="see the laws command",
    )
    check.add_argument(
        "--examples",
        type=_positive_int,
        default=200,
        help="examples per property's search (Hypothesis's max_examples); the searches together "
        "simulate more distinct examples than this, since each property has its own search and "
        "shrinking tries more (summary.json counts them)",
    )
    check.add_argument("--seed", type=int, default=0, help="seed of the search")
    check.add_argument("--out", type=Path, default=Path("out/check"), help="folder for the results")
    check.add_argument(
        "--properties",
        action="append",
        metavar="NAMES",
        help="comma-separated subset (repeatable); default: all",
    )
    check.add_argument(
        "--horizon",
        type=_horizon,
        default=None,
        help="simulated time per example in s; default: the scenario's (30 s)",
    )
    _design_options(check)
    check.add_argument(
        "--require",
        action="append",
        metavar="'NAME: FORMULA'",
        help="an STL requirement over the trace's signals, checked as a property (repeatable; "
        "e.g. 'settle: eventually[0:10] always (abs(z1) < 0.01)'); with --require or "
        "--requirements, the built-in properties are checked only if --properties names them",
    )
    check.add_argument(
        "--requirements",
        action="append",
        type=Path,
        metavar="FILE",
        help="a TOML file of [[requirement]] tables (name, formula, and claim to add it to the "
        "claims registry); repeatable",
    )
    check.add_argument("--no-shrink", action="store_true", help="record failures without shrinking")
    check.add_argument(
        "--iid",
        type=_non_negative_int,
        default=0,
        metavar="N",
        help="after the searches, N scenarios drawn independently (verification.iid): per trace "
        "property k violations of n and the Clopper-Pearson 95 %% upper bound; 0 skips it",
    )
