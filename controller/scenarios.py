"""Scenarios: everything that defines one closed-loop run, checked against the paper's assumptions.

A :class:`Scenario` refuses, when it is built, any value that breaks an assumption of the paper or
that no run could use, with a :class:`~controller.errors.ScenarioError` naming the assumption and
the offending value. :func:`paper_static` and :func:`paper_dynamic` are Sections IV-A and IV-B.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
import types
import typing
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from controller.blf import Gains, laws
from controller.constraints import (
    Constraint,
    ConstraintSample,
    EllipseConstraint,
    StaticBox,
    time_grid,
)
from controller.designs import DEFAULT, offered_design
from controller.errors import ScenarioError
from controller.references import Circle, Reference, ReferenceSample
from controller.robot import Robot

Array = NDArray[np.float64]


@dataclass(frozen=True)
class Scenario:
    """One closed-loop run: robot, initial state, constraint, reference, gains, law and horizon.

    Parameters
    ----------
    robot
        The true plant, with the robot's base position in the task frame.
    theta_hat0
        Initial parameter estimate ``theta_hat(0)`` for ``[m1, m2]``.
    initial_position, initial_velocity
        End-effector position ``x(0)`` and velocity ``xdot(0)`` in the task frame.
    elbow
        Branch of the inverse kinematics for the initial configuration: ``+1`` for ``q2 > 0``,
        ``-1`` for ``q2 < 0``. The region holds no singularity, so the branch is kept for the run.
    constraint, reference
        Limits ``kc(t)`` and desired trajectory ``xd(t)``.
    gains
        ``lambda, Gamma, Kv, Kz``.
    law
        Name of the adaptation law, a key of :func:`controller.blf.laws`.
    design
        Name of the controller design, a key of :func:`controller.designs.designs`; the default
        is the paper's. Its own condition on the initial position replaces (33).
    horizon
        Simulated time in s.
    singularity_margin
        Smallest ``|sin q2|`` allowed anywhere in the region (Assumption 1): ``|det J| =
        l1 l2 |sin q2|``, so this floor keeps ``J^-1`` and hence ``Mx``, ``Cx`` well conditioned.
    torque_limit
        The actuators' limits ``tau_max_i`` in N m, or ``None`` (the paper's ideal actuators).
        The law computes its ``tau``; the plant receives each ``tau_i`` cut to
        ``[-tau_max_i, tau_max_i]`` (:func:`saturated`). Theorem 1 does not cover a limit.

    Raises
    ------
    ScenarioError
        If any assumption of the paper is broken, naming it and the offending value.
    """

    robot: Robot = field(default_factory=Robot)
    theta_hat0: tuple[float, float] = (0.0, 0.0)
    initial_position: tuple[float, float] = (0.0, 0.0)
    initial_velocity: tuple[float, float] = (0.0, 0.0)
    elbow: int = 1
    constraint: Constraint = field(default_factory=StaticBox)
    reference: Reference = field(default_factory=Circle)
    gains: Gains = field(default_factory=Gains)
    law: str = "paper"
    design: str = DEFAULT
    horizon: float = 30.0
    singularity_margin: float = 0.05
    torque_limit: tuple[float, float] | None = None

    def __post_init__(self) -> None:
        _check_types(self, "scenario")
        _check_values(self)
        _check_assumptions(self)

    def replace(self, **changes: object) -> Scenario:
        """A copy with some fields changed, checked again."""
        return dataclasses.replace(self, **changes)  # type: ignore[arg-type]

    def time_grid(self) -> Array:
        """The times at which the assumptions that hold over time are checked."""
        return time_grid(self.reference, self.constraint, self.horizon)

    def signals_at(self, t: Array) -> tuple[ReferenceSample, ConstraintSample]:
        """``xd`` and ``kc`` with their derivatives at ``t``."""
        reference = self.reference.sample(t)
        return reference, self.constraint.limits(t, reference)


def saturated(tau: Array, limit: tuple[float, float] | None) -> Array:
    """The torque the plant receives: each ``tau_i`` cut to ``[-limit_i, limit_i]``.

    ``None`` is no limit (``tau`` itself). On balls or other numbers (an ``object`` array) the
    cut is ``(|tau + L| - |tau - L|) / 2``, which equals it in exact arithmetic and is rounded
    outward as its parts are.
    """
    if limit is None:
        return tau
    bound = np.asarray(limit, dtype=float)
    if np.asarray(tau).dtype == object:
        balls: Array = (abs(tau + bound) - abs(tau - bound)) / 2
        return balls
    return np.clip(tau, -bound, bound)


def _describe(hint: object) -> str:
    if typing.get_origin(hint) in (typing.Union, types.UnionType):
        return " or ".join(_describe(option) for option in typing.get_args(hint))
    if hint is type(None):
        return "None"
    if hint is float:
        return "a real number"
    if hint is int:
        return "an integer"
    if hint is str:
        return "a string"
    if typing.get_origin(hint) is tuple:
        return f"a tuple of {len(typing.get_args(hint))} real numbers"
    return f"a {getattr(hint, '__name__', hint)}"


def _fits(value: object, hint: object) -> bool:
    if typing.get_origin(hint) in (typing.Union, types.UnionType):
        return any(_fits(value, option) for option in typing.get_args(hint))
    if hint is type(None):
        return value is None
    if hint is float:
        return isinstance(value, numbers.Real) and not isinstance(value, bool)
    if hint is int:
        return isinstance(value, numbers.Integral) and not isinstance(value, bool)
    if hint is str:
        return isinstance(value, str)
    if typing.get_origin(hint) is tuple:
        args = typing.get_args(hint)
        return (
            isinstance(value, tuple)
            and len(value) == len(args)
            and all(_fits(v, a) for v, a in zip(value, args, strict=True))
        )
    return isinstance(hint, type) and isinstance(value, hint)


_HINTS: dict[type, dict[str, Any]] = {}


def _hints(cls: type) -> dict[str, Any]:
    """The resolved field types of a class, once (resolving the annotations' text is slow)."""
    if cls not in _HINTS:
        _HINTS[cls] = typing.get_type_hints(cls)
    return _HINTS[cls]


def _check_types(value: object, path: str) -> None:
    """Every field of a scenario, and of its parts, has the type and length it is declared with.

    Raises
    ------
    ScenarioError
        Naming the field (``scenario.robot.base``), what it must be and what it is.
    """
    hints = _hints(type(value))
    for f in dataclasses.fields(value):  # type: ignore[arg-type]
        item, hint, where = getattr(value, f.name), hints[f.name], f"{path}.{f.name}"
        if not _fits(item, hint):
            raise ScenarioError("field types", f"{where} must be {_describe(hint)}, got {item!r}")
        if dataclasses.is_dataclass(item) and not isinstance(item, type):
            _check_types(item, where)


def _numbers(value: object, path: str) -> list[tuple[str, float]]:
    """Every number in a (nested) scenario value, with a dotted path naming it."""
    if isinstance(value, bool | str):
        return []
    if isinstance(value, int | float):
        return [(path, float(value))]
    if isinstance(value, tuple | list):
        return [n for i, v in enumerate(value) for n in _numbers(v, f"{path}[{i}]")]
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return [
            n
            for f in dataclasses.fields(value)
            for n in _numbers(getattr(value, f.name), f"{path}.{f.name}")
        ]
    return []


#: Largest magnitude of any number in a scenario: far beyond any physical value here (metres,
#: kilograms, seconds, gains), and small enough that squares and products cannot overflow.
MAGNITUDE = 1e6


def _check_values(s: Scenario) -> None:
    for name, number in _numbers(s, "scenario"):
        if not math.isfinite(number):
            raise ScenarioError("finite values", f"{name} = {number}")
        if abs(number) > MAGNITUDE:
            raise ScenarioError(
                "finite values", f"|{name}| = {abs(number):g} exceeds {MAGNITUDE:g}"
            )
    positive = {
        "robot.m1": s.robot.m1,
        "robot.m2": s.robot.m2,
        "robot.l1": s.robot.l1,
        "robot.l2": s.robot.l2,
        "gains.lam": s.gains.lam,
        "horizon": s.horizon,
        "singularity_margin": s.singularity_margin,
        **{
            f"gains.{g}[{i}]": getattr(s.gains, g)[i] for g in ("Gamma", "Kv", "Kz") for i in (0, 1)
        },
    }
    for name, number in positive.items():
        if not number > 0:
            raise ScenarioError("positive masses, lengths, gains and horizon", f"{name} = {number}")
    for i, limit in enumerate(s.torque_limit or ()):
        if not limit > 0:
            raise ScenarioError(
                "torque limits", f"torque_limit[{i}] = {limit}: a limit must be positive"
            )
    if s.elbow not in (1, -1):
        raise ScenarioError("elbow branch", f"elbow must be +1 or -1, got {s.elbow!r}")
    known = laws()
    if s.law not in known:
        raise ScenarioError("adaptation law", f"unknown law {s.law!r}; known: {sorted(known)}")
    offered_design(s.design)
    if known[s.law].mutation and s.design != DEFAULT:
        raise ScenarioError(
            "controller design",
            f"law {s.law!r} is a mutant of the {DEFAULT} design, not of {s.design!r}",
        )


def _worst(margin: Array) -> tuple[int, int]:
    """Time index and axis of the smallest margin over a ``(time, axis)`` grid."""
    k, axis = np.unravel_index(int(np.argmin(margin)), margin.shape)
    return int(k), int(axis)


def _check_assumptions(s: Scenario) -> None:
    t = s.time_grid()
    reference, limits = s.signals_at(t)
    k, i = _worst(limits.kc)
    if not limits.kc[k, i] > 0:
        raise ScenarioError(
            "Assumption 3", f"kc_{i + 1}(t={t[k]:.4g}) = {limits.kc[k, i]:.6g} <= 0"
        )
    for name, values in (("kc_dot", limits.kc_dot), ("kc_ddot", limits.kc_ddot)):
        if not np.all(np.isfinite(values)):
            raise ScenarioError("Assumption 3", f"{name} is not finite on [0, {s.horizon}]")
    inside = limits.kc - np.abs(reference.xd)
    k, i = _worst(inside)
    if not inside[k, i] > 0:
        raise ScenarioError(
            "Assumption 2",
            f"the reference leaves the region: |xd_{i + 1}(t={t[k]:.4g})| = "
            f"{abs(reference.xd[k, i]):.6g} >= kc_{i + 1} = {limits.kc[k, i]:.6g}",
        )
    _check_workspace(s)
    offered_design(s.design).check_start(s)


def _check_workspace(s: Scenario) -> None:
    """Assumption 1 over the whole region ``|x_i| <= C_i``, not only at the start.

    ``cos q2`` grows with the distance ``r`` from the base, so its extremes over the box are at
    the nearest point and the farthest corner; the arm reaches the box without a singularity iff
    ``|cos q2| <= sqrt(1 - margin^2)`` at both.
    """
    robot = s.robot
    bound = s.constraint.bound()
    base = np.asarray(robot.base, dtype=float)
    nearest = np.clip(base, -bound, bound)
    corners = np.array([[sx * bound[0], sy * bound[1]] for sx in (-1, 1) for sy in (-1, 1)])
    farthest = corners[np.argmax(np.sum((corners - base) ** 2, axis=1))]
    limit = math.sqrt(1.0 - min(s.singularity_margin, 1.0) ** 2)
    for point, what in ((nearest, "nearest"), (farthest, "farthest")):
        c2 = float(robot.elbow_cosine(point))
        if abs(c2) > limit:
            state = "out of reach" if abs(c2) > 1 else "singular or too close to a singularity"
            raise ScenarioError(
                "Assumption 1",
                f"the region |x_i| <= {tuple(bound.tolist())} holds a point {state} for base "
                f"{robot.base}: at its {what} point {tuple(point.tolist())}, "
                f"cos q2 = {c2:.4f} (|sin q2| must be >= {s.singularity_margin})",
            )


def paper_static(**changes: object) -> Scenario:
    """Section IV-A: the circle (40) inside the static box ``|x_i| < 0.15`` m.

    Paper values: ``m = (1.5, 1.0)`` kg, ``l = (0.3, 0.3)`` m, ``lambda = 1``, ``Gamma = I``,
    ``Kv = I``, ``Kz = 4 I``, end-effector at rest at the origin. Choices the paper leaves open:

    - base at ``(0, -0.35)`` m: the box is reachable with ``|sin q2| >= 0.62`` everywhere in it
      (and in the ellipse's box of Section IV-B), so Assumption 1 holds with a wide margin;
    - ``theta_hat(0) = (0, 0)``: no prior knowledge of the masses;
    - elbow branch ``+1`` (``q2 > 0``);
    - horizon 30 s: more than two periods of the circle (period ``4 pi`` s).

    Any field can be overridden by keyword.
    """
    return Scenario(**changes)  # type: ignore[arg-type]


def paper_dynamic(**changes: object) -> Scenario:
    """Section IV-B: the circle (40) under the ellipse-derived limits (41), ``a = (0.2, 0.15)`` m.

    The choices left open by the paper are those of :func:`paper_static`.
    """
    return Scenario(**{"constraint": EllipseConstraint(), **changes})  # type: ignore[arg-type]


class Base(NamedTuple):
    """A base scenario, as the command line, the campaign and the claims know it by name."""

    #: Builds it; keyword arguments change fields (``law=``, ``design=``, ...).
    make: Callable[..., Scenario]
    #: One line: which section of the paper it is.
    summary: str


SCENARIOS: dict[str, Base] = {
    "paper-static": Base(paper_static, "Section IV-A: the circle (40) in the box |x_i| < 0.15 m"),
    "paper-dynamic": Base(paper_dynamic, "Section IV-B: the circle (40) under the limits (41)"),
}
"""The base scenarios by name: the paper's two."""
