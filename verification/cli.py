"""Command line of the harness: ``python -m verification {reproduce,check,replay,laws,scenarios}``.

Exit status: 0 when every checked property holds (or the command succeeded), 1 when a property
is violated (confirmed), 2 for bad usage or a refused scenario.
"""

from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

from controller import LAWS, Scenario, ScenarioError, paper_dynamic, paper_static
from verification import mutants, properties
from verification.counterexample import confirm, scenario_from_json, write_atomic
from verification.properties import SampledStates
from verification.report import write_claims, write_report
from verification.search import CheckSummary, run_check
from verification.simulation import simulate

SCENARIOS: dict[str, tuple[Callable[..., Scenario], str]] = {
    "paper-static": (paper_static, "Section IV-A: the circle (40) in the box |x_i| < 0.15 m"),
    "paper-dynamic": (paper_dynamic, "Section IV-B: the circle (40) under the limits (41)"),
}

assert mutants.MUTANTS  # registering the mutants' laws is what makes --law accept them


MUTANT_PROPERTIES = tuple(p for p in properties.PROPERTIES if p != "region")


class _UsageError(Exception):
    pass


def _reproduce(args: argparse.Namespace) -> int:
    scenarios = {name: SCENARIOS[name][0](law=args.law) for name in args.scenario or SCENARIOS}
    traces = {}
    for i, (name, scenario) in enumerate(scenarios.items(), 1):
        start = time.perf_counter()
        print(f"[{i}/{len(scenarios)}] simulating {name} ({scenario.horizon:g} s) ...", flush=True)
        trace = simulate(scenario, rtol=args.rtol)
        print(
            f"      {trace.status}; {trace.accepted} steps in {time.perf_counter() - start:.2f} s"
        )
        traces[name] = trace
    print(f"writing figures to {args.out}/ ...", flush=True)
    command = "python -m verification reproduce --out " + str(args.out)
    files = write_report(traces, Path(args.out), command)
    print(f"wrote {len(files)} files: {', '.join(f.name for f in files)}")
    return 0


def _property_names(given: list[str] | None) -> tuple[str, ...]:
    if not given:
        return properties.PROPERTIES
    names = [n.strip() for item in given for n in item.split(",") if n.strip()]
    unknown = sorted(set(names) - set(properties.PROPERTIES))
    if unknown:
        raise _UsageError(
            f"unknown properties {unknown}; known: {', '.join(properties.PROPERTIES)}"
        )
    return tuple(n for n in properties.PROPERTIES if n in names)


def _progress() -> Callable[[int, dict[str, float]], None]:
    start = time.perf_counter()
    interactive = sys.stderr.isatty()
    last = [0.0]

    def show(count: int, margins: dict[str, float]) -> None:
        now = time.perf_counter()
        if now - last[0] < (0.2 if interactive else 5.0):
            return
        last[0] = now
        worst = min(margins.items(), key=lambda item: item[1])
        line = (
            f"{count} examples ({count / max(now - start, 1e-9):.1f}/s); "
            f"smallest margin: {worst[0]} {worst[1]:.3g}"
        )
        print(
            ("\r" + line).ljust(80) if interactive else line,
            end="" if interactive else "\n",
            file=sys.stderr,
            flush=True,
        )

    return show


def _table(summary: CheckSummary) -> str:
    lines = [f"{'property':<13} {'status':<14} {'examples':>8} {'min margin':>11}  counterexample"]
    for name, result in summary.properties.items():
        margin = f"{result.min_margin:.3g}" if math.isfinite(result.min_margin) else "-"
        where = result.counterexample.json if result.counterexample else ""
        lines.append(f"{name:<13} {result.status:<14} {result.examples:>8} {margin:>11}  {where}")
    return "\n".join(lines)


def _check(args: argparse.Namespace) -> int:
    names = _property_names(args.properties)
    if args.examples < 1:
        raise _UsageError(f"--examples must be at least 1, got {args.examples}")
    base = SCENARIOS[args.scenario][0](
        law=args.law, **({"horizon": args.horizon} if args.horizon else {})
    )
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    print(
        f"checking {', '.join(names)} on {args.scenario} under law {args.law}: "
        f"{args.examples} examples, seed {args.seed}",
        file=sys.stderr,
    )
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
    )
    print(file=sys.stderr)
    write_atomic(out / "summary.json", (json.dumps(summary.to_json(), indent=2) + "\n").encode())
    print(_table(summary))
    print(
        f"summary: {out / 'summary.json'} ({summary.examples} examples in {summary.seconds:.1f} s)"
    )
    return 1 if summary.violated else 0


def _replay(args: argparse.Namespace) -> int:
    try:
        record = json.loads(Path(args.file).read_text(encoding="utf-8"))
    except (OSError, ValueError) as error:
        raise _UsageError(f"cannot read {args.file}: {error}") from error
    scenario = scenario_from_json(record["scenario"])
    name = record["property"]
    states = None
    if "states" in record:
        states = SampledStates(np.asarray(record["states"]["t"]), np.asarray(record["states"]["y"]))
    if name in properties.STATE_PROPERTIES:
        if states is None:
            raise _UsageError(f"{args.file} holds no sampled states for {name}")
        verdict = properties.check_states(scenario, states, (name,))[name]
    else:
        verdict = properties.check_trace(simulate(scenario), (name,))[name]
    confirmation, _ = confirm(scenario, name, states)
    print(f"{name}: {verdict.status} (margin {verdict.margin:.4g}, t = {verdict.time:.6g})")
    print(f"  {verdict.detail}")
    outcome = "confirmed" if confirmation.confirmed else "not confirmed"
    print(f"confirmation: {outcome} by {confirmation.method}, margin {confirmation.margin:.4g}")
    if args.viewer:
        recording = record.get("recording")
        if not recording or not Path(recording).exists():
            raise _UsageError(f"no recording next to {args.file}")
        subprocess.run([sys.executable, "-m", "rerun", recording], check=False)
    return 1 if verdict.violated and confirmation.confirmed else 0


def _mutants(args: argparse.Namespace) -> int:
    # region fails for the correct controller too (the limits (41) are not the ellipse), so it
    # cannot tell a mutant from the controller it mutates.
    names = _property_names(args.properties or [",".join(MUTANT_PROPERTIES)])
    out = Path(args.out)
    rows, killed = [], 0
    start = time.perf_counter()
    for i, mutant in enumerate(mutants.MUTANTS, 1):
        caught = ""
        for scenario in args.scenario or list(SCENARIOS):
            summary = run_check(
                SCENARIOS[scenario][0](law=mutant.law),
                scenario_name=scenario,
                law=mutant.law,
                examples=args.examples,
                seed=args.seed,
                out=out / mutant.name,
                names=names,
                shrink=False,
                stop_at_first=True,
            )
            found = [n for n, r in summary.properties.items() if r.status == "violated"]
            if found:
                caught = f"{', '.join(found)} on {scenario} ({summary.examples} examples)"
                break
        killed += bool(caught)
        rows.append((mutant.name, caught or "SURVIVED", mutant.defect))
        print(
            f"[{i}/{len(mutants.MUTANTS)}] {mutant.name}: {caught or 'survived'}", file=sys.stderr
        )
    print(f"{'mutant':<22} {'caught by':<48} defect")
    for name, caught, defect in rows:
        print(f"{name:<22} {caught:<48} {defect}")
    total = len(mutants.MUTANTS)
    print(
        f"kill rate: {killed}/{total} = {100 * killed / total:.0f} % "
        f"({args.examples} examples per mutant and scenario, seed {args.seed}, "
        f"{time.perf_counter() - start:.0f} s)"
    )
    return 0 if killed == total else 1


def _claims(args: argparse.Namespace) -> int:
    try:
        path = write_claims(Path(args.folder), Path(args.out))
    except FileNotFoundError as error:
        raise _UsageError(str(error)) from error
    print(f"wrote {path}")
    return 0


def _laws(args: argparse.Namespace) -> int:
    for name, law in LAWS.items():
        print(f"{name}\t{law.summary}")
    return 0


def _scenarios(args: argparse.Namespace) -> int:
    for name, (_, summary) in SCENARIOS.items():
        print(f"{name}\t{summary}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``python -m verification``."""
    parser = argparse.ArgumentParser(
        prog="python -m verification",
        description="Verification harness for the adaptive BLF controller of a two-link arm: "
        "reproduce the paper's simulations, search for scenarios that break Theorem 1's claims, "
        "replay counterexamples. Exit status: 0 all hold, 1 a confirmed violation, 2 bad usage "
        "or a refused scenario.",
    )
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    reproduce = commands.add_parser(
        "reproduce", help="regenerate the paper's Figures 1-6 into a folder"
    )
    reproduce.add_argument("--out", type=Path, default=Path("reports"), help="output folder")
    reproduce.add_argument(
        "--scenario", action="append", choices=sorted(SCENARIOS), help="only these (repeatable)"
    )
    reproduce.add_argument(
        "--law", default="paper", choices=sorted(LAWS), metavar="LAW", help="adaptation law"
    )
    reproduce.add_argument("--rtol", type=float, default=1e-8, help="relative tolerance")
    reproduce.set_defaults(run=_reproduce)

    check = commands.add_parser(
        "check",
        help="search scenarios around a base for violations of the paper's claims",
        description="Hypothesis varies the base scenario (initial state, masses, estimates, "
        "constraint shape, reference, gains, robot base), simulates each example, checks the "
        "properties, shrinks every failure to a minimal one, confirms it with an independent "
        "integrator and writes <property>-<hash>.rrd and .json into --out, with summary.json. "
        "Properties: " + "; ".join(f"{k}: {v}" for k, v in properties.CLAIMS.items()),
    )
    check.add_argument(
        "--scenario", default="paper-static", choices=sorted(SCENARIOS), help="base scenario"
    )
    check.add_argument(
        "--law", default="paper", choices=sorted(LAWS), metavar="LAW", help="see the laws command"
    )
    check.add_argument("--examples", type=int, default=200, help="examples to generate")
    check.add_argument("--seed", type=int, default=0, help="seed of the search")
    check.add_argument("--out", type=Path, default=Path("out/check"), help="folder for the results")
    check.add_argument(
        "--properties", action="append", metavar="NAMES", help="comma-separated subset"
    )
    check.add_argument("--horizon", type=float, default=None, help="simulated time per example, s")
    check.add_argument("--no-shrink", action="store_true", help="record failures without shrinking")
    check.set_defaults(run=_check)

    replay = commands.add_parser("replay", help="re-simulate and re-check a counterexample")
    replay.add_argument("file", type=Path, help="a counterexample .json written by check")
    replay.add_argument(
        "--viewer", action="store_true", help="open its recording in the Rerun viewer"
    )
    replay.set_defaults(run=_replay)

    mutants_ = commands.add_parser(
        "mutants", help="run the search on every mutant and print the kill rate"
    )
    mutants_.add_argument(
        "--examples", type=int, default=100, help="budget per mutant and scenario"
    )
    mutants_.add_argument("--seed", type=int, default=0, help="seed of the searches")
    mutants_.add_argument(
        "--scenario", action="append", choices=sorted(SCENARIOS), help="bases to try"
    )
    mutants_.add_argument(
        "--properties", action="append", metavar="NAMES", help="comma-separated subset"
    )
    mutants_.add_argument(
        "--out", type=Path, default=Path("out/mutants"), help="folder for the results"
    )
    mutants_.set_defaults(run=_mutants)

    claims = commands.add_parser("claims", help="the claims table from the summaries of checks")
    claims.add_argument("folder", type=Path, help="folder holding <search>/summary.json")
    claims.add_argument("--out", type=Path, default=Path("reports/claims.md"), help="markdown file")
    claims.set_defaults(run=_claims)

    commands.add_parser("laws", help="list the laws --law accepts").set_defaults(run=_laws)
    commands.add_parser("scenarios", help="list the scenarios --scenario accepts").set_defaults(
        run=_scenarios
    )
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line and return its exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        status: int = args.run(args)
    except (_UsageError, ScenarioError) as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    return status
