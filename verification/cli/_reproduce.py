"""``reproduce``: the paper's figures, and the feasible sets, into a folder."""

from __future__ import annotations

import argparse
import contextlib
import time
from pathlib import Path
from typing import TYPE_CHECKING

from verification.catalog import RTOL_RANGE
from verification.cli._options import (
    _all_laws,
    _base,
    _design_options,
    _known_scenarios,
    _non_negative_int,
    _rtol,
    _UsageError,
    _workers_option,
    _writable,
)

if TYPE_CHECKING:
    from concurrent.futures import ProcessPoolExecutor

    from controller import Scenario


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
        from verification.outputs import write_feasible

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
