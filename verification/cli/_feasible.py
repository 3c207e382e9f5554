"""``feasible``: each design's guaranteed and observed sets of initial positions."""

from __future__ import annotations

import argparse
import functools
import math
import sys
import time
from collections.abc import Callable
from pathlib import Path

from verification.catalog import TORQUE_SERIES
from verification.cli._options import (
    _all_designs,
    _known_scenarios,
    _offered_design,
    _positive_int,
    _refused_plugins,
    _UsageError,
    _workers_option,
    _writable,
)


def _feasible(args: argparse.Namespace) -> int:
    from controller.designs import DESIGNS
    from verification.outputs import write_feasible
    from verification.search import BASELINE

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

    def progress(what: str) -> None:
        print(f"[{time.perf_counter() - start:.0f} s] {what} ...", file=sys.stderr, flush=True)

    write: Callable[..., list[Path]] = write_feasible
    if args.torque_limits is not None:
        from verification.outputs import write_torque_series

        write = functools.partial(write_torque_series, limits=args.torque_limits)
    files = write(
        scenarios,
        out,
        designs=chosen,
        grid=args.grid,
        bisections=args.bisections,
        workers=args.workers,
        progress=progress,
    )
    print(f"wrote {', '.join(str(f) for f in files)}")
    return 0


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
    feasible.add_argument(
        "--torque-limits",
        type=_limits,
        nargs="?",
        const=TORQUE_SERIES,
        default=None,
        metavar="N,N,...",
        help="instead of the maps, each design's observed set under each of these torque "
        "limits per joint in N m and under none: feasible-torque.json and feasible-torque.png "
        f"(without a list: {','.join(f'{v:g}' for v in TORQUE_SERIES)})",
    )
    _workers_option(feasible)


def _limits(text: str) -> tuple[float, ...]:
    try:
        values = tuple(float(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a list of numbers N,N,...: {text!r}") from None
    if not all(math.isfinite(v) and v > 0 for v in values):
        raise argparse.ArgumentTypeError(f"every limit must be a positive number of N m: {text!r}")
    return tuple(sorted(set(values)))
