"""``replay``: re-simulate and re-check one counterexample."""

from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from verification.catalog import UNDECIDED
from verification.cli._options import _all_designs, _known_scenarios, _refused_plugins, _UsageError

if TYPE_CHECKING:
    from controller import Scenario


def _search_base(path: Path, scenario: Scenario) -> Scenario:
    """The scenario a counterexample's search varied, from the ``summary.json`` beside it.

    It is the named paper scenario under its law and design (the counterexample itself when there is
    no summary, or the design refuses that scenario's start).
    """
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
        certify,
        check_faithful,
        replay,
        violation_kind,
        write_certificate,
    )
    from verification.search import Shown, amend, write_shown

    path = Path(args.file)
    if args.certify and args.design is not None:
        raise _UsageError("--certify encloses the file's own run: it cannot go with --design")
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
        shown = checks.trace_verdict(confirming, name, replayed.requirement)
        kind, happened = violation_kind(confirming, shown, confirmation.outcome)
        print(f"what happened: {kind or 'not violated'}" if shown.violated else "what happened:")
        print(f"  {happened if shown.violated else 'the re-check does not violate ' + name}")
    faithful = check_faithful(
        scenario,
        name,
        confirmation,
        confirming,
        independent=args.independent,
        states=states,
        requirement=replayed.requirement,
    )
    print(f"is the fast path faithful? {faithful.verdict} {faithful.method}".rstrip())
    print(f"  {faithful.detail}")
    if args.independent:
        amend(path, faithful)
    if args.certify:
        certificate = certify(path)
        low, high = certificate.margin
        print(
            f"is the violation certain? {certificate.outcome} at t = {certificate.time:.6g} s "
            f"(margin in [{low:.4g}, {high:.4g}], width {certificate.width:.3g}, "
            f"{certificate.steps} steps, {certificate.seconds:.1f} s; {certificate.method})"
        )
        print(f"  {certificate.reason}")
        write_certificate(path, certificate)
        print(f"certificate written into {path}")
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
        "--certify",
        action="store_true",
        help="answer 'is the violation certain?' by a validated integration on balls of "
        "controller/'s closed loop from the exact initial state (up to 60 s), and write the "
        "certificate into the .json",
    )
    replay.add_argument(
        "--design",
        default=None,
        choices=[*_all_designs(), *_refused_plugins()],
        metavar="NAME",
        help="replay under this controller design instead of the file's (see designs)",
    )
