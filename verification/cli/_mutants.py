"""``mutants``: the search run on every planted defect, and the kill rate."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from verification.cli._options import (
    _known_scenarios,
    _positive_int,
    _property_names,
    _writable,
)


def _mutants(args: argparse.Namespace) -> int:
    from verification.search import MUTANT_PROPERTIES, kill_mutants

    names = _property_names(args.properties or [",".join(MUTANT_PROPERTIES)])
    out = _writable(Path(args.out))

    def shown(index: int, total: int, name: str, found: str) -> None:
        print(f"[{index}/{total}] {name}: {found}", file=sys.stderr)

    table = kill_mutants(
        out,
        examples=args.examples,
        seed=args.seed,
        names=names,
        scenarios=args.scenario,
        progress=shown,
    )
    print(f"{'planted defect':<32} {'expected':<15} {'found':<48} defect")
    for row in table.rows:
        print(f"{row.name:<32} {row.expected:<15} {row.found:<48} {row.defect}")
    print(
        f"kill rate: {table.killed}/{table.total} = {100 * table.killed / table.total:.0f} % "
        f"({table.examples} examples per search, seed {table.seed}, {table.seconds:.0f} s)"
    )
    return 0 if table.killed == table.total else 4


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
