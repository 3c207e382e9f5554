"""Command line: ``python -m verification reproduce --out reports/``."""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Sequence
from pathlib import Path

from controller import LAWS, Scenario, ScenarioError, paper_dynamic, paper_static
from verification.report import write_report
from verification.simulation import simulate

SCENARIOS = {"paper-static": paper_static, "paper-dynamic": paper_dynamic}


def _reproduce(args: argparse.Namespace) -> int:
    try:
        scenarios: dict[str, Scenario] = {
            name: SCENARIOS[name](law=args.law) for name in args.scenario or SCENARIOS
        }
    except ScenarioError as error:
        print(f"refused: {error}", file=sys.stderr)
        return 2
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


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``python -m verification``."""
    parser = argparse.ArgumentParser(
        prog="python -m verification",
        description="Verification harness for the adaptive BLF controller of a two-link arm.",
    )
    commands = parser.add_subparsers(dest="command", required=True)
    reproduce = commands.add_parser(
        "reproduce", help="regenerate the paper's Figures 1-6 and a README into a folder"
    )
    reproduce.add_argument("--out", type=Path, default=Path("reports"), help="output folder")
    reproduce.add_argument(
        "--scenario", action="append", choices=sorted(SCENARIOS), help="run only these (repeatable)"
    )
    reproduce.add_argument("--law", default="paper", choices=sorted(LAWS), help="adaptation law")
    reproduce.add_argument("--rtol", type=float, default=1e-8, help="relative tolerance")
    reproduce.set_defaults(run=_reproduce)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line and return its exit status."""
    args = build_parser().parse_args(argv)
    status: int = args.run(args)
    return status
