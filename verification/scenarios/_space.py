"""The scenario space: one description that the searches and the i.i.d. phase both read.

:data:`DISTRIBUTION` states the ranges of every varied part of a scenario, and the
probabilities with which the i.i.d. phase (:mod:`verification.iid`) draws them;
:mod:`verification.scenarios._strategies` draws from the same ranges with Hypothesis, which chooses
its own distribution within them and shrinks toward the base. :data:`STATE_DISTRIBUTION` and
:func:`states_from_units` are the same for the sampled states of the state properties. The
helpers below say where a reference fits and from where a region is reachable, for both.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from controller import (
    SCENARIOS,
    BreathingBox,
    Circle,
    Constraint,
    EllipseConstraint,
    Reference,
    Robot,
    Scenario,
    ScenarioError,
)
from controller.designs import design_of

Array = NDArray[np.float64]


@dataclass(frozen=True)
class SampledStates:
    """Times and closed-loop states ``[q, qdot, theta_hat]`` at which the proof is checked."""

    t: Array
    y: Array


#: ``alpha`` of (20) at states ``(t, y)`` of a scenario, shape ``(n, 2)``, as the run computes
#: it (for a mutant law, only the fast path does: :func:`verification.properties.kernel_alpha`).
AlphaAt = Callable[[Scenario, Array, Array], Array]


def span(spec: dict[str, Any]) -> tuple[float, float]:
    """``(low, high)`` of a range of :data:`DISTRIBUTION` or :data:`STATE_DISTRIBUTION`."""
    return float(spec["low"]), float(spec["high"])


#: Where the sampled states put each axis' barrier variable ``xi_i``, as a fraction of the way
#: to the barrier on its side. The proof's inequalities are tight, and a wrong term shows,
#: in bands a uniform draw almost never hits: near ``z_i = 0`` (``rho`` and the damping share
#: fall like ``xi^4`` and ``xi^2`` while an error in ``alpha`` or ``alpha_dot`` falls only like
#: ``xi``: a defect shows only where both ``|xi_i| < ~0.02``), and near the barrier (``g`` and
#: ``V1`` grow like ``1 / (1 - |xi|)``). The finite differences of ``proof_steps`` need room
#: along the flow, so the barrier band stops at ``|xi| = 1 - 1e-4``.
XI_BANDS = ("uniform", "near zero", "zero", "near the barrier")


_PI = math.pi
#: How far from the true masses a "near" initial estimate may be, as a fraction of them.
NEAR_ESTIMATE = 0.01

#: The proposal distribution, as data: what :func:`draw_scenario` reads, and what a summary
#: states. ``uniform`` and ``log-uniform`` are on ``[low, high]``; ``keep`` is the probability of
#: keeping the base's value; ``choices`` map an option to its probability.
DISTRIBUTION: dict[str, Any] = {
    "conditioned_on": "the scenario is valid (Assumptions 1-3 and (33)); refused draws are "
    "redrawn and counted",
    "constraint": {
        "choices": {
            "base": 0.25,
            "StaticBox": 0.25,
            "EllipseConstraint": 0.25,
            "BreathingBox": 0.25,
        },
        "size": {"law": "uniform", "low": 0.04, "high": 0.25, "unit": "m"},
        "breathing_amplitude_fraction": {"law": "uniform", "low": 0.0, "high": 0.3},
        "breathing_rate": {"law": "uniform", "low": 0.0, "high": 2.0, "unit": "rad/s"},
        "breathing_phase": {"law": "uniform", "low": -_PI, "high": _PI, "unit": "rad"},
    },
    "reference": {
        "keep": 0.5,
        "keep_applies": "only when the base's circle fits the drawn region",
        "choices": {"Circle": 0.5, "Lissajous": 0.5},
        "fill": {"law": "uniform", "low": 0.05, "high": 0.98},
        "rate": {"law": "uniform", "low": -2.0, "high": 2.0, "unit": "rad/s", "excluded": 1e-3},
        "phase": {"law": "uniform", "low": -_PI, "high": _PI, "unit": "rad"},
        "circle_share": {"law": "uniform", "low": 0.2, "high": 1.0},
        "lissajous_share": {"law": "uniform", "low": 0.1, "high": 1.0},
        "lissajous_center": {"law": "uniform", "low": -1.0, "high": 1.0},
    },
    "robot": {
        "masses": {"keep": 0.5, "law": "uniform", "low": 0.2, "high": 5.0, "unit": "kg"},
        "lengths": {"keep": 0.5, "law": "uniform", "low": 0.2, "high": 0.45, "unit": "m"},
        "base": {"keep": 0.5, "keep_applies": "only when the region is reachable from it"},
        "base_x_fraction": {"law": "uniform", "low": -0.5, "high": 0.5},
        "base_depth": {"law": "uniform", "low": "1.01 r_low", "high": "0.99 d_high"},
    },
    "initial_position": {
        "choices": {"origin": 0.5, "per axis": 0.5},
        "origin": "the base's start, or the start box's centre if the base's start is outside it",
        "per_axis": {"choices": {"edge": 0.5, "anywhere": 0.5}},
        "edge": {"values": [0.9, 0.99, 0.999, 0.9999], "sign": "+ or - with 0.5 each"},
        "anywhere": {"law": "uniform", "low": -0.9999, "high": 0.9999},
        "unit": "fraction of the design's start box half-width from its centre (for the paper's "
        "design (33): kc_i(0) around 0)",
    },
    "initial_velocity": {"keep": 0.5, "law": "uniform", "low": -1.0, "high": 1.0, "unit": "m/s"},
    "theta_hat0": {
        "choices": {"base": 1 / 3, "near": 1 / 3, "far": 1 / 3},
        "near": {
            "law": "uniform",
            "low": 1 - NEAR_ESTIMATE,
            "high": 1 + NEAR_ESTIMATE,
            "unit": "factor of the true mass",
        },
        "far": {"law": "uniform", "low": -1.0, "high": 3.0, "unit": "factor of the true mass"},
    },
    "elbow": {"choices": {"base": 0.5, "flipped": 0.5}},
    "gains": {
        "keep": 0.5,
        "lam": {"law": "log-uniform", "low": 0.05, "high": 20.0},
        "Gamma": {"law": "log-uniform", "low": 0.01, "high": 20.0},
        "Kv": {"law": "log-uniform", "low": 1e-3, "high": 20.0},
        "Kz": {"law": "log-uniform", "low": 0.1, "high": 20.0},
    },
}


#: How a base's torque limit is varied, per axis: kept, or scaled by a log-uniform factor.
#: Around a base without a limit nothing is drawn, so no draw (and no search) has one, and
#: :data:`DISTRIBUTION`, which summaries state, is as it was before limits existed.
TORQUE_LIMIT: dict[str, Any] = {
    "applies": "only around a base with a torque limit",
    "keep": 0.5,
    "law": "log-uniform",
    "low": 0.5,
    "high": 2.0,
    "unit": "factor of the base's limit, per axis",
}


#: The distribution of the one state each draw gets for the state properties, as data (what
#: :func:`draw_states` reads): the unit table of
#: :func:`verification.scenarios._strategies.states_from_units`.
STATE_DISTRIBUTION: dict[str, Any] = {
    "per_scenario": "one state per accepted scenario, from a stream of its own",
    "t": {"law": "uniform", "low": 0.0, "high": 1.0, "unit": "share of the horizon"},
    "xi_band": {
        "choices": dict.fromkeys(XI_BANDS, 1 / len(XI_BANDS)),
        "each_axis": "independently",
        "fraction": "of the way to the design's barrier on the side of the sign (never past "
        "the region): uniform 0.98 m; near zero 10^(-8 + 6.3 m); zero 0; near the barrier "
        "1 - 10^(-4 + 2.3 m)",
    },
    "band_magnitude": {"law": "uniform", "low": 0.0, "high": 1.0, "symbol": "m"},
    "band_sign": {"choices": {"+": 0.5, "-": 0.5}},
    "near_v": {
        "probability": 0.5,
        "then": "v = xdot - alpha placed at sign(u) 10^(-8 + 6 |u|) m/s per axis, u the rate",
        "else": "joint rates 3 u rad/s",
    },
    "rate": {"law": "uniform", "low": -1.0, "high": 1.0, "symbol": "u"},
    "estimate": {"law": "uniform", "low": -0.25, "high": 1.0, "unit": "8 kg (theta_hat)"},
}


#: Largest ``|cos q2|`` the strategies allow anywhere in the region: ``|sin q2| >= 0.1``, twice
#: the scenarios' default singularity margin, so rounding never decides validity.
COS_LIMIT = math.sqrt(1 - 0.1**2)


def reference_room(constraint: Constraint) -> tuple[float, float, bool]:
    """Half-widths a reference centred at the origin may use, and whether they are an ellipse's."""
    if isinstance(constraint, EllipseConstraint):
        a = constraint.semi_axes
        return a[0], a[1], True
    if isinstance(constraint, BreathingBox):
        low = np.asarray(constraint.mean) - np.abs(constraint.amplitude)
        return float(low[0]), float(low[1]), False
    c = constraint.bound()
    return float(c[0]), float(c[1]), False


def fits(reference: Reference, r1: float, r2: float) -> bool:
    """Whether ``reference`` is a circle within 98 % of the room ``r1``, ``r2``.

    The room is that of :func:`reference_room`.
    """
    if not isinstance(reference, Circle):
        return False
    reach = math.hypot(*reference.center) + abs(reference.radius)
    return reach <= 0.98 * min(r1, r2)


def reachable(robot: Robot, bound: np.ndarray, r_low: float, r_high: float) -> bool:
    """Whether the whole box ``|x_i| <= bound_i`` lies between the radii ``r_low``, ``r_high``.

    The radii are around ``robot``'s base, and keep ``|cos q2| <= COS_LIMIT``.
    """
    base = np.asarray(robot.base)
    nearest = np.clip(base, -bound, bound)
    corners = np.array([[sx * bound[0], sy * bound[1]] for sx in (-1, 1) for sy in (-1, 1)])
    far = float(np.max(np.linalg.norm(corners - base, axis=1)))
    return r_low < float(np.linalg.norm(nearest - base)) and far < r_high


#: Columns of the unit table :func:`states_from_units` maps to states: ``t`` as a share of the
#: horizon, each axis' ``xi_i`` band fraction (see :func:`xi_fraction`), whether ``v`` is placed
#: near 0, the joint rates (or the signs and decades of ``v``) and ``theta_hat``, in ``[-1, 1]``
#: and ``[-0.25, 1]`` units of :data:`STATE_SCALES`.
STATE_UNITS = (
    "t",
    "fraction_1",
    "fraction_2",
    "near_v",
    "rate_1",
    "rate_2",
    "estimate_1",
    "estimate_2",
)

#: Joint rate (rad/s) and ``theta_hat`` (kg) per unit of the table.
STATE_SCALES = {"rate": 3.0, "estimate": 8.0}


def xi_fraction(band: str, magnitude: float, sign: float) -> float:
    """Where ``band`` (:data:`XI_BANDS`) puts ``xi_i``: a fraction of the way to the barrier.

    This is for a ``magnitude`` in ``[0, 1]`` and a ``sign`` of +-1.
    """
    if band == "zero":
        return 0.0
    if band == "near zero":
        return sign * float(10.0 ** (-8.0 + 6.3 * magnitude))  # 1e-8 ... 0.02
    if band == "near the barrier":
        return sign * (1.0 - float(10.0 ** (-4.0 + 2.3 * magnitude)))  # 0.98 ... 0.9999
    return sign * 0.98 * magnitude


def states_from_units(scenario: Scenario, table: Array, alpha: AlphaAt) -> SampledStates:
    """The states a unit table (rows by :data:`STATE_UNITS`) describes for ``scenario``.

    ``alpha`` gives the stabilising function the velocity errors are placed against.

    The barrier is the design's, and never beyond the region ``|x_i| < kc_i`` (for the quadratic
    design, whose ``|xi_i| = 1`` at its scale may lie outside, the band "near the barrier" is
    near the constraint). With ``near_v`` set, the velocity error ``v = xdot - alpha`` is placed
    at ``|v_i|`` from 1e-8 to 1e-2 m/s, where the coupling and damping terms vanish, the rate
    columns giving its signs and decades; else the joint rates are drawn freely.
    """
    t = table[:, 0] * scenario.horizon
    reference, limits = scenario.signals_at(t)
    share = table[:, 1:3]
    # The design's limits, within the region Assumption 1 covers (only the quadratic design's
    # reach past it: its scale kc(0) is not a barrier).
    barrier = design_of(scenario).limits(scenario, limits, reference)
    above = np.minimum(barrier.k_b, limits.kc - reference.xd)
    below = np.minimum(barrier.k_a, limits.kc + reference.xd)
    x = reference.xd + np.where(share > 0, share * above, share * below)
    robot = scenario.robot
    q = robot.inverse_kinematics(x, scenario.elbow)
    qdot = STATE_SCALES["rate"] * table[:, 4:6]
    theta_hat = STATE_SCALES["estimate"] * table[:, 6:8]
    near = table[:, 3] > 0
    if near.any():
        # alpha depends on (t, x) alone: read it at the sampled position, then aim xdot at it.
        alpha_at = alpha(scenario, t, np.column_stack((q, qdot, theta_hat)))
        v = np.sign(table[:, 4:6]) * 10.0 ** (-8.0 + 6.0 * np.abs(table[:, 4:6]))
        wanted = np.linalg.solve(robot.jacobian(q), (alpha_at + v)[..., None])[..., 0]
        qdot = np.where(near[:, None], wanted, qdot)
    return SampledStates(t, np.column_stack((q, qdot, theta_hat)))


def design_base(name: str, design: str, **changes: Any) -> Scenario:
    """The base scenario ``name`` under ``design`` (and ``changes``: law, horizon, ...).

    A design that cannot start from the paper's start (the constant barrier refuses the origin:
    its limits are the worst-case margin around ``xd``) starts at rest at ``xd(0)``, which every
    design admits (Assumption 2). The campaign's cells and the claims' runs are built so.

    Raises
    ------
    KeyError
        For a name that is not one of :data:`controller.SCENARIOS`.
    ScenarioError
        If the changes break an assumption from either start.
    """
    from controller.designs import DEFAULT as PAPER

    make = SCENARIOS[name].make
    try:
        return make(design=design, **changes)
    except ScenarioError:
        if design == PAPER:
            raise
        xd0 = make(**{**changes, "design": PAPER}).reference.sample(0.0).xd
        return make(design=design, **changes, initial_position=(float(xd0[0]), float(xd0[1])))
