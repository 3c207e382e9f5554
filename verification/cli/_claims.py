"""``claims``: the claims registry from the summaries of checks."""

from __future__ import annotations

import argparse
from pathlib import Path

from verification.cli._options import _requirements, _UsageError


def _claims(args: argparse.Namespace) -> int:
    from verification.outputs import write_claims

    requirements = _requirements(args)
    try:
        path = write_claims(Path(args.folder), Path(args.out), args.feasible_set, requirements)
    except (OSError, ValueError) as error:
        raise _UsageError(str(error)) from error
    print(f"wrote {path} and {path.with_suffix('.json')}")
    return 0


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
