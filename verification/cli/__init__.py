"""Command line of the harness: ``python -m verification COMMAND``.

Exit status (:data:`EXIT_CODES`): 0 when every checked property holds or the command succeeded,
1 when a violation is confirmed (and only then), 2 for bad usage or refused input (one line on
stderr, before any work starts), 3 for an internal error (with its traceback) or a defect of the
harness (the fast path and ``controller/`` disagree), 4 when ``mutants`` finds a deliberately
broken controller that survived, 5 when nothing was confirmed but some property is undecided
(``unresolved``, ``inconclusive``, ...), 130 when interrupted.
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import json
import math
import os
import subprocess
import sys
import time
import traceback
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, NoReturn

from verification import catalog
from verification.catalog import (
    ATOL_RANGE,
    CLOSED_OUTPUT,
    EXIT_CODES,
    RTOL_RANGE,
    STATUSES,
    UNDECIDED,
    UNDECIDED_STATUSES,
    check_tolerances,
    verdict_exit,
)
from verification.files import FolderBusy, check_writable, exclusive, write_atomic

if TYPE_CHECKING:
    from concurrent.futures import ProcessPoolExecutor

    from controller import Scenario
    from verification.search import CheckSummary

# numpy, the controller, the compiled kernel, scipy, Hypothesis, rerun and matplotlib load
# inside the commands that use them: `python -m verification --help` needs none of them, and
# only the command named has its arguments (and their choices: scenarios, laws, designs) built.

#: The paper's design, the default of --design (controller.designs.DEFAULT).
DEFAULT_DESIGN = "tv-asymmetric-blf"


def _known_scenarios() -> dict[str, Any]:
    """:data:`controller.SCENARIOS`, loaded on first use."""
    from controller import SCENARIOS

    return SCENARIOS


def _all_laws() -> dict[str, Any]:
    """:func:`controller.laws`, loaded on first use."""
    from controller import laws as known

    return known()


def _all_designs() -> dict[str, Any]:
    """:func:`controller.designs.designs`, loaded on first use."""
    from controller.designs import designs as known

    return known()


def _refused_plugins() -> dict[str, str]:
    """:func:`controller.designs.refused_designs`, loaded on first use."""
    from controller.designs import refused_designs as refused

    return refused()


def _offered_design(name: str) -> Any:
    """:func:`controller.designs.offered_design`, loaded on first use."""
    from controller.designs import offered_design as offered

    return offered(name)


MUTANT_PROPERTIES = tuple(p for p in catalog.PROPERTIES if p != "region")


class _UsageError(Exception):
    pass


def run_search(*args: Any, **kwargs: Any) -> CheckSummary:
    """:func:`verification.search._check.run_check`, loaded (with Hypothesis) on first use."""
    from verification.search import run_check as search

    return search(*args, **kwargs)


class _Parser(argparse.ArgumentParser):
    """An argument parser whose usage errors are one line and exit status 2."""

    def error(self, message: str) -> NoReturn:
        print(f"error: {self.prog}: {message} (see --help)", file=sys.stderr)
        raise SystemExit(2)


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1, got {value}")
    return value


def _non_negative_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be at least 0, got {value}")
    return value


def _horizon(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"must be a positive number of seconds, got {text}")
    return value


def _rtol(text: str) -> float:
    try:
        value = float(text)
        check_tolerances(value, ATOL_RANGE[0])
    except ValueError as error:
        raise argparse.ArgumentTypeError(str(error) if "rtol" in str(error) else text) from None
    return value


def _position(text: str) -> tuple[float, float]:
    try:
        values = tuple(float(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"not two numbers X,Y: {text!r}") from None
    if len(values) != 2 or not all(math.isfinite(v) for v in values):
        raise argparse.ArgumentTypeError(f"must be two finite numbers X,Y in m, got {text!r}")
    return values[0], values[1]


def _base(args: argparse.Namespace, name: str, **changes: object) -> Scenario:
    """The named scenario under ``--law`` and ``--design``, from ``--initial-position`` and
    ``--initial-velocity`` if given.

    Raises
    ------
    ScenarioError
        If the design cannot start from that position (its condition and the value).
    """
    if args.initial_position is not None:
        changes["initial_position"] = args.initial_position
    if args.initial_velocity is not None:
        changes["initial_velocity"] = args.initial_velocity
    made: Scenario = _known_scenarios()[name].make(law=args.law, design=args.design, **changes)
    return made


def _workers_option(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--workers",
        type=_positive_int,
        default=os.cpu_count() or 1,
        help="processes that compute the feasible sets' rows (default: the cores)",
    )


def _writable(folder: Path) -> Path:
    try:
        check_writable(folder)
    except OSError as error:
        raise _UsageError(f"cannot write to --out {folder}: {error}") from error
    return folder


def _reproduce(args: argparse.Namespace) -> int:
    if args.feasible_grid == 1:
        raise _UsageError("--feasible-grid must be 0 (skip the sets) or at least 2, got 1")
    scenarios = {name: _base(args, name) for name in args.scenario or _known_scenarios()}
    _writable(Path(args.out))
    with contextlib.ExitStack() as stack:
        pool = None
        if args.feasible_grid and args.workers > 1:
            from verification.search import start_pool

            # Started first: one of its processes loads the maps' integrator meanwhile.
            pool = stack.enter_context(start_pool(args.workers))
        return _reproduce_with(args, scenarios, pool)


def _reproduce_with(
    args: argparse.Namespace, scenarios: dict[str, Scenario], pool: ProcessPoolExecutor | None
) -> int:
    """``reproduce`` once its pool (for the maps, if any) is started."""
    from verification.outputs import write_report
    from verification.simulation import simulate

    traces = {}
    for i, (name, scenario) in enumerate(scenarios.items(), 1):
        start = time.perf_counter()
        print(f"[{i}/{len(scenarios)}] simulating {name} ({scenario.horizon:g} s) ...", flush=True)
        trace = simulate(scenario, rtol=args.rtol)
        print(
            f"      {trace.status}; {trace.accepted} steps in {time.perf_counter() - start:.2f} s"
        )
        traces[name] = trace
    written = []
    if args.feasible_grid:
        from verification.search import write_feasible

        start = time.perf_counter()
        print(
            f"feasible initial positions, {args.feasible_grid} x {args.feasible_grid} starts per "
            f"design and scenario on {args.workers} processes ...",
            flush=True,
        )
        written = write_feasible(
            {name: _known_scenarios()[name].make() for name in scenarios},
            Path(args.out),
            grid=args.feasible_grid,
            workers=args.workers,
            pool=pool,
            progress=lambda what: print(
                f"      [{time.perf_counter() - start:.0f} s] {what} ...", flush=True
            ),
        )
    print(f"writing figures to {args.out}/ ...", flush=True)
    command = "python -m verification reproduce --out " + str(args.out)
    files = [*written, *write_report(traces, Path(args.out), command)]
    print(f"wrote {len(files)} files: {', '.join(f.name for f in files)}")
    return 0


def _property_names(given: list[str] | None) -> tuple[str, ...]:
    if not given:
        return catalog.PROPERTIES
    names = [n.strip() for item in given for n in item.split(",") if n.strip()]
    if not names:
        raise _UsageError(f"--properties names no property; known: {', '.join(catalog.PROPERTIES)}")
    unknown = sorted(set(names) - set(catalog.PROPERTIES))
    if unknown:
        raise _UsageError(f"unknown properties {unknown}; known: {', '.join(catalog.PROPERTIES)}")
    return tuple(n for n in catalog.PROPERTIES if n in names)


def _progress() -> Callable[[str, int, dict[str, float]], None]:
    """A progress line on stderr: the phase, examples so far, rate, and the smallest margin."""
    start = time.perf_counter()
    interactive = sys.stderr.isatty()
    last_time, last_phase = 0.0, ""

    def show(phase: str, count: int, margins: dict[str, float]) -> None:
        nonlocal last_time, last_phase
        now = time.perf_counter()
        if phase == last_phase and now - last_time < (0.2 if interactive else 5.0):
            return
        last_time, last_phase = now, phase
        worst = min(margins.items(), key=lambda item: item[1])
        line = (
            f"{phase}: {count} examples ({count / max(now - start, 1e-9):.1f}/s); "
            f"smallest margin: {worst[0]} {worst[1]:.3g}"
        )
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
    return "\n".join(lines)


def _requirements(args: argparse.Namespace) -> list[Any]:
    """The STL requirements of ``--require`` and ``--requirements``, parsed (exit 2 on a bad
    formula, naming it and the column, before any simulation)."""
    if not (args.require or args.requirements):
        return []
    from verification.properties import stl

    given = [stl.parse_option(text) for text in args.require or []]
    for path in args.requirements or []:
        given.extend(stl.load_file(Path(path)))
    return given


def _check(args: argparse.Namespace) -> int:
    requirements = _requirements(args)
    # With requirements and no --properties, only the requirements are checked.
    names = _property_names(args.properties) if args.properties or not requirements else ()
    changes = {} if args.horizon is None else {"horizon": args.horizon}
    base = _base(args, args.scenario, **changes)
    if requirements:
        from verification.properties import stl

        names = (*names, *stl.register(requirements, horizon=base.horizon))
    out = _writable(Path(args.out))
    try:
        with exclusive(out):
            try:
                return _run_check(args, base, names, out)
            except KeyboardInterrupt:
                _interrupted_before_any_summary(args, names, out)
                raise
    except FolderBusy as error:
        raise _UsageError(str(error)) from error


def _interrupted_before_any_summary(
    args: argparse.Namespace, names: tuple[str, ...], out: Path
) -> None:
    """Leave an ``interrupted`` summary of a check stopped before it wrote one (while it
    loaded its modules or compiled its kernel): every property ``not searched``."""
    path = out / "summary.json"
    if path.exists():
        return
    from verification.search import CheckSummary, PropertyResult

    results = {
        name: PropertyResult(name, catalog.CLAIMS[name], "not searched", 0, math.inf, None)
        for name in names
    }
    summary = CheckSummary(
        args.scenario, args.law, args.seed, 0, args.examples, 0.0, results, "interrupted"
    )
    write_atomic(path, (json.dumps(summary.to_json(), indent=2) + "\n").encode())


def _run_check(args: argparse.Namespace, base: Scenario, names: tuple[str, ...], out: Path) -> int:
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

    try:
        with recordings_aside():  # loads Rerun beside the search, for its first recording
            summary = run_search(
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


def _campaign(args: argparse.Namespace) -> int:
    import os

    from verification import campaign

    settings: dict[str, Any] = {}
    if args.config is not None:
        try:
            settings = campaign.load_config(args.config)
        except campaign.CampaignError as error:
            raise _UsageError(str(error)) from error
    given = {
        "designs": args.designs,
        "laws": args.laws,
        "scenarios": args.scenarios,
        "properties": ",".join(args.properties) if args.properties else None,
        "seeds": args.seeds,
        "examples": args.examples,
        "iid": args.iid,
        "horizon": args.horizon,
    }
    settings.update({k: v for k, v in given.items() if v is not None})
    workers = args.workers or settings.pop("workers", None) or os.cpu_count() or 1
    settings.pop("workers", None)
    try:
        cells = campaign.matrix(settings)
    except campaign.CampaignError as error:
        raise _UsageError(str(error)) from error
    if not isinstance(workers, int) or isinstance(workers, bool) or workers < 1:
        raise _UsageError(f"workers must be a positive integer, got {workers!r}")
    security = None
    if args.tls_ca_file or args.tls_cert or args.tls_key:
        if not (args.tls_ca_file and args.tls_cert and args.tls_key):
            raise _UsageError("--tls-ca-file, --tls-cert and --tls-key go together")
        from distributed import Security

        security = Security(  # type: ignore[no-untyped-call]
            tls_ca_file=str(args.tls_ca_file),
            tls_client_cert=str(args.tls_cert),
            tls_client_key=str(args.tls_key),
            require_encryption=True,
        )
    out = _writable(Path(args.out))
    try:
        with exclusive(out):
            return campaign.run_and_show(cells, out, args.scheduler, workers, security, args.force)
    except FolderBusy as error:
        raise _UsageError(str(error)) from error


def _search_base(path: Path, scenario: Scenario) -> Scenario:
    """The scenario a counterexample's search varied, from the ``summary.json`` beside it: the
    named paper scenario under its law and design (the counterexample itself when there is no
    summary, or the design refuses that scenario's start)."""
    from verification.search import Summary

    try:
        summary = Summary.read(path.parent / "summary.json")
        base: Scenario = _known_scenarios()[summary.scenario].make(
            law=scenario.law, design=scenario.design
        )
        return base
    except (OSError, ValueError, KeyError):  # a ScenarioError is a ValueError
        return scenario


def _replay(args: argparse.Namespace) -> int:
    from verification.simulation import IncompleteRun

    try:
        return _replayed(args)
    except IncompleteRun as defect:
        print(f"HARNESS DEFECT: {defect} (exit 3)", file=sys.stderr)
        return 3


def _replayed(args: argparse.Namespace) -> int:
    from verification import properties as checks
    from verification.rechecks import (
        CounterexampleError,
        check_faithful,
        replay,
        violation_kind,
    )
    from verification.search import Shown, amend, write_shown

    path = Path(args.file)
    try:
        replayed = replay(path, args.design)
    except CounterexampleError as error:
        raise _UsageError(str(error)) from error
    record, name, scenario = replayed.record, replayed.name, replayed.scenario
    states, verdict = replayed.states, replayed.verdict
    confirmation, confirming = replayed.confirmation, replayed.confirming
    named = record.get("recording")
    recording = path.parent / (named if isinstance(named, str) else f"{path.stem}.rrd")
    print(
        f"{name}: {verdict.status} on the fast path "
        f"(margin {verdict.margin:.4g}, t = {verdict.time:.6g})"
    )
    print(f"  {verdict.detail}")
    print(
        f"is it a numerical artifact? re-check by {confirmation.method}: "
        f"{confirmation.outcome} (margin {confirmation.margin:.4g})"
    )
    print(f"  {confirmation.detail}")
    if confirming is not None:
        shown = checks.check_trace(confirming, (name,))[name]
        kind, happened = violation_kind(confirming, shown, confirmation.outcome)
        print(f"what happened: {kind or 'not violated'}" if shown.violated else "what happened:")
        print(f"  {happened if shown.violated else 'the re-check does not violate ' + name}")
    faithful = check_faithful(
        scenario, name, confirmation, confirming, independent=args.independent, states=states
    )
    print(f"is the fast path faithful? {faithful.verdict} {faithful.method}".rstrip())
    print(f"  {faithful.detail}")
    if args.independent:
        amend(path, faithful)
    if not recording.is_file() and (verdict.violated or confirmation.confirmed):
        # Recordings are rebuilt from the JSON, which is what a report keeps.
        again = Shown(name, scenario, verdict, None, states, confirmation, confirming, faithful)
        write_shown(recording, again, _search_base(path, scenario))
        print(f"recording written: {recording}")
    if faithful.verdict == "disagrees":
        print("HARNESS DEFECT: the two implementations disagree (exit 3)", file=sys.stderr)
        return 3
    if args.viewer:
        if not recording.is_file():
            raise _UsageError(f"no recording beside {path}: the violation is not reproduced")
        subprocess.run(
            [sys.executable, "-m", "rerun", "--bind", "127.0.0.1", str(recording)], check=False
        )
    if not verdict.violated:
        return 0
    if confirmation.confirmed:
        return 1
    return UNDECIDED if confirmation.outcome in ("unresolvable", "inconclusive") else 0


def _mutants(args: argparse.Namespace) -> int:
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
        return run_search(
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


def _claims(args: argparse.Namespace) -> int:
    from verification.outputs import write_claims

    requirements = _requirements(args)
    try:
        path = write_claims(Path(args.folder), Path(args.out), args.feasible_set, requirements)
    except (OSError, ValueError) as error:
        raise _UsageError(str(error)) from error
    print(f"wrote {path} and {path.with_suffix('.json')}")
    return 0


def _pictures(args: argparse.Namespace) -> int:
    from verification import recordings as pictures

    folder = Path(args.folder)
    if not folder.is_dir():
        raise _UsageError(f"{folder} is not a folder")
    failed = 0
    try:
        for recording, what, failure in pictures.render_folder(folder, args.force, args.timeout):
            print(f"{recording}: {what}", file=sys.stderr if failure else sys.stdout)
            failed += failure
    except pictures.ToolsMissing as error:
        print(f"error: {error}", file=sys.stderr)
        return 4
    return 3 if failed else 0


def _laws(args: argparse.Namespace) -> int:
    for name, law in _all_laws().items():
        print(f"{name}\t{law.summary}")
    return 0


def _feasible(args: argparse.Namespace) -> int:
    from controller.designs import DESIGNS
    from verification.search import BASELINE, write_feasible

    if args.grid < 2:
        raise _UsageError(f"--grid must be at least 2, got {args.grid}")
    out = _writable(Path(args.out))
    scenarios = {
        name: _known_scenarios()[name].make() for name in args.scenario or _known_scenarios()
    }
    chosen = tuple(dict.fromkeys(args.design)) if args.design else tuple(DESIGNS)
    for name in chosen:
        _offered_design(name)  # a refused plug-in exits 2 naming its condition, before any run
    if BASELINE not in chosen:  # every map is against the constant barrier
        chosen = (*chosen, BASELINE)
    start = time.perf_counter()
    files = write_feasible(
        scenarios,
        out,
        designs=chosen,
        grid=args.grid,
        bisections=args.bisections,
        workers=args.workers,
        progress=lambda what: print(
            f"[{time.perf_counter() - start:.0f} s] {what} ...", file=sys.stderr, flush=True
        ),
    )
    print(f"wrote {', '.join(str(f) for f in files)}")
    return 0


def _designs(args: argparse.Namespace) -> int:
    for name, design in _all_designs().items():
        default = " (default)" if name == DEFAULT_DESIGN else ""
        print(f"{name}{default}\t{design.summary}")
    for name, why in _refused_plugins().items():
        print(f"{name} (refused)\t{why}")
    return 0


def _scenarios(args: argparse.Namespace) -> int:
    for name, (_, summary) in _known_scenarios().items():
        print(f"{name}\t{summary}")
    return 0


def _epilog() -> str:
    return "exit status: " + "; ".join(f"{code} {text}" for code, text in EXIT_CODES.items())


def _design_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--design",
        default=DEFAULT_DESIGN,
        choices=[*_all_designs(), *_refused_plugins()],
        metavar="NAME",
        help="controller design (see the designs command): " + ", ".join(_all_designs()),
    )
    parser.add_argument(
        "--initial-position",
        type=_position,
        default=None,
        metavar="X,Y",
        help="start at this end-effector position in m instead of the scenario's; "
        "the design's own start condition must hold there",
    )
    parser.add_argument(
        "--initial-velocity",
        type=_position,
        default=None,
        metavar="VX,VY",
        help="start at this end-effector velocity in m/s instead of the scenario's (at rest)",
    )


# -- the commands' arguments ------------------------------------------------------------


def _reproduce_arguments(reproduce: argparse.ArgumentParser) -> None:
    reproduce.add_argument("--out", type=Path, default=Path("reports"), help="output folder")
    reproduce.add_argument(
        "--scenario",
        action="append",
        choices=sorted(_known_scenarios()),
        help="only these (repeatable)",
    )
    reproduce.add_argument(
        "--law", default="paper", choices=sorted(_all_laws()), metavar="LAW", help="adaptation law"
    )
    _design_options(reproduce)
    reproduce.add_argument(
        "--rtol",
        type=_rtol,
        default=1e-8,
        help=f"relative tolerance, in [{RTOL_RANGE[0]:g}, {RTOL_RANGE[1]:g}]",
    )
    reproduce.add_argument(
        "--feasible-grid",
        type=_non_negative_int,
        default=41,
        help="starts per row and rows of each design's feasible-set grid (0: skip the sets)",
    )
    _workers_option(reproduce)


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


def _campaign_arguments(campaign: argparse.ArgumentParser) -> None:
    campaign.add_argument("--out", type=Path, required=True, help="folder of the campaign")
    campaign.add_argument("--config", type=Path, help="a TOML file with any of the keys below")
    campaign.add_argument("--designs", help="comma-separated designs; default tv-asymmetric-blf")
    campaign.add_argument("--laws", help="comma-separated laws; default paper,sign-corrected")
    campaign.add_argument("--scenarios", help="comma-separated; default both paper scenarios")
    campaign.add_argument(
        "--properties", action="append", metavar="NAMES", help="comma-separated; default all"
    )
    campaign.add_argument("--seeds", type=_positive_int, help="seeds 1..N; default 1")
    campaign.add_argument(
        "--examples", type=_positive_int, help="examples per property's search; default 200"
    )
    campaign.add_argument(
        "--iid", type=_non_negative_int, metavar="N", help="i.i.d. draws per cell; default 0"
    )
    campaign.add_argument(
        "--horizon", type=_horizon, help="simulated time per example in s; default 30"
    )
    campaign.add_argument(
        "--workers", type=_positive_int, help="local workers; default: the number of cores"
    )
    campaign.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="connect to a running Dask scheduler (tcp:// or tls://) instead of a local cluster",
    )
    campaign.add_argument("--tls-ca-file", type=Path, help="TLS: CA certificate (with tls://)")
    campaign.add_argument("--tls-cert", type=Path, help="TLS: this client's certificate")
    campaign.add_argument("--tls-key", type=Path, help="TLS: this client's private key")
    campaign.add_argument("--force", action="store_true", help="redo finished cells too")


def _replay_arguments(replay: argparse.ArgumentParser) -> None:
    replay.add_argument("file", type=Path, help="a counterexample .json written by check")
    replay.add_argument(
        "--viewer",
        action="store_true",
        help="open its recording (beside the .json; rebuilt from it when missing) in the Rerun "
        "viewer, bound to 127.0.0.1",
    )
    replay.add_argument(
        "--independent",
        action="store_true",
        help="answer 'is the fast path faithful?' by a full re-simulation on controller/ "
        "(slow), and write its verdict into the .json and the summary.json beside it",
    )
    replay.add_argument(
        "--design",
        default=None,
        choices=[*_all_designs(), *_refused_plugins()],
        metavar="NAME",
        help="replay under this controller design instead of the file's (see designs)",
    )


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


def _claims_arguments(claims: argparse.ArgumentParser) -> None:
    claims.add_argument("folder", type=Path, help="folder holding <search>/summary.json")
    claims.add_argument(
        "--out",
        type=Path,
        default=Path("reports/claims.md"),
        help="markdown file; the registry as JSON goes beside it (claims.md -> claims.json)",
    )
    claims.add_argument(
        "--feasible-set",
        type=Path,
        default=None,
        help="feasible-set.json for the headline claim (default: the one beside --out, if any)",
    )
    claims.add_argument(
        "--requirements",
        action="append",
        type=Path,
        metavar="FILE",
        help="a requirements file (as check takes): each [[requirement]] with a claim adds a "
        "claim to the registry, judged by the searches that checked it (repeatable)",
    )
    claims.set_defaults(require=None)


def _pictures_arguments(pictures: argparse.ArgumentParser) -> None:
    pictures.add_argument("folder", type=Path, help="folder searched for .rrd files")
    pictures.add_argument(
        "--force", action="store_true", help="redraw pictures newer than their recordings"
    )
    pictures.add_argument(
        "--timeout", type=_horizon, default=90.0, help="seconds allowed per recording"
    )


def _feasible_arguments(feasible: argparse.ArgumentParser) -> None:
    feasible.add_argument("--out", type=Path, default=Path("reports"), help="output folder")
    feasible.add_argument(
        "--scenario",
        action="append",
        choices=sorted(_known_scenarios()),
        help="only these (repeatable)",
    )
    feasible.add_argument(
        "--grid", type=_positive_int, default=41, help="rows, and starts per row, of the grid"
    )
    feasible.add_argument(
        "--bisections", type=_positive_int, default=8, help="halvings across the boundary"
    )
    feasible.add_argument(
        "--design",
        action="append",
        choices=[*_all_designs(), *_refused_plugins()],
        metavar="NAME",
        help="only these designs (repeatable; see designs), each against the constant barrier; "
        "default: the built-in three",
    )
    _workers_option(feasible)


@dataclass(frozen=True)
class Command:
    """One command of ``python -m verification``: its name, its help, how it reads its
    arguments and what it runs (returning the exit status)."""

    name: str
    help: str
    description: str | None = None
    arguments: Callable[[argparse.ArgumentParser], None] = lambda parser: None
    run: Callable[[argparse.Namespace], int] = lambda args: 0


COMMANDS: tuple[Command, ...] = (
    Command(
        "reproduce",
        "regenerate the paper's Figures 1-6 into a folder",
        arguments=_reproduce_arguments,
        run=_reproduce,
    ),
    Command(
        "check",
        "search scenarios around a base for violations of the paper's claims",
        description="Hypothesis varies the base scenario (initial state, masses, estimates, "
        "constraint shape, reference, gains, robot base), simulates each example, checks the "
        "properties, shrinks every failure to a minimal one, re-checks it with an independent "
        "integrator and writes <property>-<hash>.rrd and .json into --out, with summary.json "
        "(rewritten after each property's search, so an interrupted check leaves one). "
        "Properties: "
        + "; ".join(f"{k}: {v}" for k, v in catalog.CLAIMS.items())
        + ". Statuses: "
        + "; ".join(f"{k}: {v}" for k, v in STATUSES.items())
        + ".",
        arguments=_check_arguments,
        run=_check,
    ),
    Command(
        "campaign",
        "run the matrix of checks (design x law x scenario x seed) on Dask, resumably",
        description="Each cell is one check (searches, then the i.i.d. phase) of one design, "
        "law, base scenario, property set and seed, run as a Dask task: locally on a "
        "LocalCluster of single-threaded workers bound to 127.0.0.1, or on the workers of "
        "--scheduler. Each finished cell is written to OUT/cells/<cell-id>/ (summary.json "
        "last); OUT/campaign.json and OUT/claims.md are regenerated from what is there. A "
        "second run does only the cells not finished. Default: the matrix behind "
        "reports/claims.md (both paper scenarios, laws paper and sign-corrected, all "
        "properties, seed 1). Exit status 1 only if some cell has a confirmed violation, 3 if "
        "a cell crashed or found a harness defect.",
        arguments=_campaign_arguments,
        run=_campaign,
    ),
    Command(
        "replay",
        "re-simulate and re-check a counterexample",
        arguments=_replay_arguments,
        run=_replay,
    ),
    Command(
        "mutants",
        "run the search on every mutant and print the kill rate",
        arguments=_mutants_arguments,
        run=_mutants,
    ),
    Command(
        "claims",
        "the claims registry (every claim of the paper, its checks and its status per law) from "
        "the summaries of checks, the numerical checks and feasible-set.json",
        arguments=_claims_arguments,
        run=_claims,
    ),
    Command(
        "pictures",
        "render each recording (.rrd) under a folder to a PNG beside it, as the viewer lays it "
        "out, with the time cursor on the violation",
        description="Runs rerun-sdk's viewer headless under xvfb-run (bound to 127.0.0.1) with "
        "Mesa's software Vulkan driver; exit 4 if either is missing, 3 if a recording could not "
        "be rendered (the others are still tried).",
        arguments=_pictures_arguments,
        run=_pictures,
    ),
    Command(
        "feasible",
        "each design's guaranteed and observed sets of initial positions, as JSON and maps",
        arguments=_feasible_arguments,
        run=_feasible,
    ),
    Command("laws", "list the laws --law accepts", run=_laws),
    Command("scenarios", "list the scenarios --scenario accepts", run=_scenarios),
    Command("designs", "list the controller designs --design accepts", run=_designs),
)
"""The commands, in the order ``--help`` lists them: each is its arguments and its run."""


#: ``build_parser(ALL)`` builds every command's arguments.
ALL = "*"


def build_parser(only: str | None = ALL) -> argparse.ArgumentParser:
    """The argument parser of ``python -m verification``: with the arguments of every command
    (:data:`ALL`), of the command ``only``, or of none (``None``: enough for the top level's
    ``--help``, which lists the commands; their arguments' choices need the controller)."""
    formatter = argparse.ArgumentDefaultsHelpFormatter
    parser = _Parser(
        prog="python -m verification",
        description="Verification harness for the adaptive BLF controller of a two-link arm: "
        "reproduce the paper's simulations, search for scenarios that break Theorem 1's claims, "
        "replay counterexamples.",
        epilog=_epilog(),
        formatter_class=formatter,
    )
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    def command(name: str, help_: str, **kwargs: Any) -> argparse.ArgumentParser:
        sub: argparse.ArgumentParser = commands.add_parser(
            name, help=help_, formatter_class=formatter, epilog=_epilog(), **kwargs
        )
        return sub

    for c in COMMANDS:
        sub = command(c.name, c.help, description=c.description)
        if only in (ALL, c.name):
            c.arguments(sub)
        sub.set_defaults(run=c.run)
    return parser


def _command_named(argv: Sequence[str]) -> str | None:
    """The command an argument list names: its first word that is not an option."""
    return next((word for word in argv if not word.startswith("-")), None)


def _refused(error: Exception) -> bool:
    """Whether ``error`` is refused input (:class:`controller.ScenarioError`): loaded only if
    the controller was, which raising one needs."""
    if "controller.errors" not in sys.modules:
        return False
    from controller.errors import ScenarioError

    return isinstance(error, ScenarioError)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line and return its exit status (see :data:`EXIT_CODES`)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser(_command_named(argv))
    try:
        args = parser.parse_args(argv)
    except SystemExit as exit_:
        return exit_.code if isinstance(exit_.code, int) else 2
    try:
        status: int = args.run(args)
    except _UsageError as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("\ninterrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # The reader of the output closed it (`| head`): nothing more can be shown. Point
        # stdout at nothing, so that the interpreter's own flush at exit does not fail again.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return CLOSED_OUTPUT
    except Exception as error:
        if _refused(error):  # a scenario that breaks an assumption, a bad formula, ...
            print(f"error: {error}", file=sys.stderr)
            return 2
        from verification.rechecks import interrupted_by

        if interrupted_by(error):  # an interrupt that landed inside a compiled call
            print("\ninterrupted", file=sys.stderr)
            return 130
        traceback.print_exc()
        print(
            "internal error of the harness (exit 3); please report it with the traceback above",
            file=sys.stderr,
        )
        return 3
    return status
