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
import os
import sys
import traceback
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from verification import catalog
from verification.catalog import CLOSED_OUTPUT, EXIT_CODES, STATUSES
from verification.cli._campaign import _campaign, _campaign_arguments
from verification.cli._certify import _certify, _certify_arguments
from verification.cli._check import _check, _check_arguments
from verification.cli._claims import _claims, _claims_arguments
from verification.cli._feasible import _feasible, _feasible_arguments
from verification.cli._listings import _designs, _laws, _scenarios
from verification.cli._mutants import _mutants, _mutants_arguments
from verification.cli._options import DEFAULT_DESIGN, _Parser, _UsageError
from verification.cli._pictures import _pictures, _pictures_arguments
from verification.cli._replay import _replay, _replay_arguments
from verification.cli._reproduce import _reproduce, _reproduce_arguments

# numpy, the controller, the compiled kernel, scipy, Hypothesis, rerun and matplotlib load
# inside the commands that use them: `python -m verification --help` needs none of them, and
# only the command named has its arguments (and their choices: scenarios, laws, designs) built.

__all__ = ["ALL", "COMMANDS", "DEFAULT_DESIGN", "Command", "build_parser", "main"]


def _epilog() -> str:
    return "exit status: " + "; ".join(f"{code} {text}" for code, text in EXIT_CODES.items())


@dataclass(frozen=True)
class Command:
    """One command of ``python -m verification``.

    It holds its name, its help, how it reads its arguments and what it runs (returning the exit
    status).
    """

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
        "certify",
        "enclose confirmed violations rigorously and write each certificate into its file",
        description="For each counterexample .json that a re-check confirmed, of a "
        "certifiable property (barrier, constraint, region, bounded, lyapunov): a validated "
        "integration on Arb balls of controller/'s closed loop from the file's exact initial "
        "state, until the property's margin is enclosed below zero (certified) or the budget, "
        "the enclosure's width or the horizon ends it (not certified, with the reason). A "
        "violation at the barrier or in a blow-up, and any other property, is not certified "
        "without an integration, saying why. The certificate is written into the .json "
        "atomically, as replay --certify does.",
        arguments=_certify_arguments,
        run=_certify,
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
    """The argument parser of ``python -m verification``.

    It has the arguments of every command (:data:`ALL`), of the command ``only``, or of none
    (``None``: enough for the top level's ``--help``, which lists the commands; their arguments'
    choices need the controller).
    """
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
    """Whether ``error`` is refused input (:class:`controller.ScenarioError`).

    That class is loaded only if the controller was, which raising one needs.
    """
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
