"""``certify``: enclose the violations of counterexample files rigorously, in a batch."""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from verification.cli._options import _UsageError


def _files(paths: list[Path]) -> list[Path]:
    """The counterexample files named, and those under the folders named (not summaries)."""
    out = []
    for path in paths:
        if path.is_dir():
            out += sorted(p for p in path.rglob("*.json") if p.name != "summary.json")
        elif path.is_file():
            out.append(path)
        else:
            raise _UsageError(f"no such file or folder: {path}")
    return out


def _certify(args: argparse.Namespace) -> int:
    from verification.rechecks import certify, write_certificate

    if not args.budget > 0:
        raise _UsageError(f"--budget must be a positive number of seconds, got {args.budget}")
    files = _files(args.paths)
    if not files:
        raise _UsageError("no counterexample .json under the paths given")
    certified = 0
    start = time.perf_counter()
    for i, path in enumerate(files, 1):
        record = json.loads(path.read_text(encoding="utf-8"))
        name = record.get("property") if isinstance(record, dict) else None
        if record.get("outcome") != "confirmed":
            print(f"[{i}/{len(files)}] {path}: skipped ({name}: not a confirmed violation)")
            continue
        certificate = certify(path, budget=args.budget)
        write_certificate(path, certificate)
        certified += certificate.certified
        print(
            f"[{i}/{len(files)}] {path}: {certificate.outcome} at t = {certificate.time:.6g} s "
            f"in {certificate.seconds:.1f} s; {certificate.reason}",
            flush=True,
        )
    elapsed = time.perf_counter() - start
    print(f"{certified} certified of {len(files)} files in {elapsed:.0f} s", file=sys.stderr)
    return 0


def _certify_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "paths",
        type=Path,
        nargs="+",
        help="counterexample .json files, or folders whose .json files (but summary.json) are",
    )
    parser.add_argument(
        "--budget",
        type=float,
        default=60.0,
        help="seconds each certification may take (default 60)",
    )
