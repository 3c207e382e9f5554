"""What the commands share.

Argument types, the controller's registries loaded on first use, and the refusal of bad usage
(:class:`_UsageError`, exit 2).
"""

from __future__ import annotations

import argparse
import math
import os
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any, NoReturn

from verification import catalog
from verification.catalog import ATOL_RANGE, check_tolerances
from verification.files import check_writable

if TYPE_CHECKING:
    from controller import Scenario


#: The paper's design, the default of --design: controller.designs.DEFAULT, spelled out so
#: that ``--help`` starts without importing controller/ (a test checks the two agree).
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


class _UsageError(Exception):
    pass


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


def _torque_limit(text: str) -> tuple[float, float]:
    """``N`` (both axes) or ``N1,N2``: positive torque limits in N m."""
    try:
        values = tuple(float(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"not one or two numbers N[,N]: {text!r}") from None
    if len(values) == 1:
        values = values * 2
    if len(values) != 2 or not all(math.isfinite(v) and v > 0 for v in values):
        raise argparse.ArgumentTypeError(
            f"must be one or two positive numbers N[,N] in N m, got {text!r}"
        )
    return values[0], values[1]


def _base(args: argparse.Namespace, name: str, **changes: object) -> Scenario:
    """The named scenario under ``--law`` and ``--design``.

    It starts from ``--initial-position`` and ``--initial-velocity``, and has the actuators of
    ``--torque-limit``, if given.

    Raises
    ------
    ScenarioError
        If the design cannot start from that position (its condition and the value).
    """
    if args.initial_position is not None:
        changes["initial_position"] = args.initial_position
    if args.initial_velocity is not None:
        changes["initial_velocity"] = args.initial_velocity
    if getattr(args, "torque_limit", None) is not None:
        changes["torque_limit"] = args.torque_limit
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


def _requirements(args: argparse.Namespace) -> list[Any]:
    """The STL requirements of ``--require`` and ``--requirements``, parsed.

    A bad formula exits 2, naming it and the column, before any simulation.
    """
    if not (args.require or args.requirements):
        return []
    from verification.properties import stl

    given = [stl.parse_option(text) for text in args.require or []]
    for path in args.requirements or []:
        given.extend(stl.load_file(Path(path)))
    return given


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
    parser.add_argument(
        "--torque-limit",
        type=_torque_limit,
        default=None,
        metavar="N[,N]",
        help="actuators that deliver at most N N m per joint (one value for both): the plant "
        "receives the law's torque cut to it; Theorem 1 assumes none (the default)",
    )
