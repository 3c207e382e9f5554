"""Hypothesis strategies for valid scenarios: Assumptions 1-3 and the design's start condition
((33) for the paper's design) hold by construction.

Every piece shrinks toward the base scenario (one of the paper's): each choice is
``just(paper value) | varied values``, and Hypothesis shrinks a ``one_of`` toward its first branch.
A scenario these strategies build and :class:`controller.Scenario` refuses is a bug here.
"""

from __future__ import annotations

import functools
import math

import numpy as np
from hypothesis import strategies as st
from numpy.typing import NDArray

from controller import (
    BreathingBox,
    Circle,
    Constraint,
    EllipseConstraint,
    Gains,
    Lissajous,
    Reference,
    Robot,
    Scenario,
    StaticBox,
)
from controller.designs import DESIGNS, Parts, design_of
from verification.properties import SampledStates, kernel_alpha

Array = NDArray[np.float64]

#: Largest ``|cos q2|`` the strategies allow anywhere in the region: ``|sin q2| >= 0.1``, twice
#: the scenarios' default singularity margin, so rounding never decides validity.
_COS_LIMIT = math.sqrt(1 - 0.1**2)


@functools.lru_cache(maxsize=256)
def _floats(low: float, high: float) -> st.SearchStrategy[float]:
    return st.floats(low, high, allow_nan=False, allow_infinity=False)


@functools.lru_cache(maxsize=64)
def _vary(paper: float, low: float, high: float) -> st.SearchStrategy[float]:
    return st.just(paper) | _floats(low, high)


@functools.lru_cache(maxsize=64)
def _pair(
    paper: tuple[float, float], low: float, high: float
) -> st.SearchStrategy[tuple[float, float]]:
    return st.just(paper) | st.tuples(_floats(low, high), _floats(low, high))


@functools.lru_cache(maxsize=16)
def gains(base: Gains) -> st.SearchStrategy[Gains]:
    """``lambda, Gamma, Kv, Kz`` from the paper's values to two decades around them."""
    return st.builds(
        Gains,
        lam=_vary(base.lam, 0.05, 20.0),
        Gamma=_pair(base.Gamma, 0.01, 20.0),
        Kv=_pair(base.Kv, 1e-3, 20.0),
        Kz=_pair(base.Kz, 0.1, 20.0),
    )


@functools.lru_cache(maxsize=16)
def constraints(base: Constraint) -> st.SearchStrategy[Constraint]:
    """Boxes of varied size, the ellipse-derived limits (41) with varied axes, breathing boxes."""
    size = st.floats(0.04, 0.25)
    breathing = st.builds(
        BreathingBox,
        mean=st.tuples(size, size),
        amplitude=st.tuples(st.floats(0.0, 0.3), st.floats(0.0, 0.3)),
        rate=st.tuples(st.floats(0.0, 2.0), st.floats(0.0, 2.0)),
        phase=st.tuples(st.floats(-math.pi, math.pi), st.floats(-math.pi, math.pi)),
    ).map(_amplitude_as_fraction)
    return (
        st.just(base)
        | st.builds(StaticBox, st.tuples(size, size))
        | st.builds(EllipseConstraint, st.tuples(size, size))
        | breathing
    )


def _amplitude_as_fraction(box: BreathingBox) -> BreathingBox:
    """Read the drawn amplitudes as fractions (< 0.3) of the means, so that ``kc > 0``."""
    amplitude = (box.amplitude[0] * box.mean[0], box.amplitude[1] * box.mean[1])
    return BreathingBox(box.mean, amplitude, box.rate, box.phase)


def _room(constraint: Constraint) -> tuple[float, float, bool]:
    """Half-widths a reference centred at the origin may use, and whether they are an ellipse's."""
    if isinstance(constraint, EllipseConstraint):
        a = constraint.semi_axes
        return a[0], a[1], True
    if isinstance(constraint, BreathingBox):
        low = np.asarray(constraint.mean) - np.abs(constraint.amplitude)
        return float(low[0]), float(low[1]), False
    c = constraint.bound()
    return float(c[0]), float(c[1]), False


# Built once: Hypothesis validates a strategy object the first time it draws from it, which
# costs more than a simulation when the objects are made anew for every example.
_BOOLEANS = st.booleans()
_FILL = st.floats(0.05, 0.98)
_RATE = st.floats(-2.0, 2.0).filter(lambda w: abs(w) > 1e-3)
_PHASE = st.floats(-math.pi, math.pi)
_CIRCLE_SHARE = st.floats(0.2, 1.0)
_CURVE_SHARE = st.floats(0.1, 1.0)
_SIGNED_UNIT = st.floats(-1.0, 1.0)


def references(draw: st.DrawFn, constraint: Constraint, paper: Reference) -> Reference:
    """A circle or Lissajous curve strictly inside the region at all times (Assumption 2),
    drawn with ``draw`` (a part of :func:`scenarios`).

    For a box the curve keeps ``|c_i| + A_i <= f room_i``; for an ellipse, a circle keeps
    ``|c| + R <= f min(a)`` and a Lissajous curve ``|c_i| + A_i <= f a_i / sqrt(2)``, with the
    fill fraction ``f < 0.98``, so a margin of at least 2 % remains.
    """
    r1, r2, ellipse = _room(constraint)
    if _fits(paper, r1, r2) and not draw(_BOOLEANS):
        return paper
    fill = draw(_FILL)
    rate, phase = _RATE, _PHASE
    if draw(_BOOLEANS):
        room = min(r1, r2) * fill
        share = draw(_CIRCLE_SHARE)
        angle = draw(phase)
        offset = (1 - share) * room
        return Circle(
            radius=share * room,
            rate=draw(rate),
            phase=draw(phase),
            center=(offset * math.cos(angle), offset * math.sin(angle)),
        )
    scale = fill / math.sqrt(2) if ellipse else fill
    amplitude, center = [], []
    for r in (r1, r2):
        share = draw(_CURVE_SHARE)
        amplitude.append(share * r * scale)
        center.append(draw(_SIGNED_UNIT) * (1 - share) * r * scale)
    return Lissajous(
        amplitude=(amplitude[0], amplitude[1]),
        rate=(draw(rate), draw(rate)),
        phase=(draw(phase), draw(phase)),
        center=(center[0], center[1]),
    )


def _fits(reference: Reference, r1: float, r2: float) -> bool:
    if not isinstance(reference, Circle):
        return False
    reach = math.hypot(*reference.center) + abs(reference.radius)
    return reach <= 0.98 * min(r1, r2)


def robots(draw: st.DrawFn, constraint: Constraint, paper: Robot) -> Robot:
    """Masses and lengths, and a base below the region from which all of it is reachable,
    drawn with ``draw`` (a part of :func:`scenarios`).

    With the base at ``(b_x, -(C_2 + d))``, ``|b_x| <= C_1``, the nearest point of the box
    ``|x_i| <= C_i`` is at distance ``d`` and the farthest corner at
    ``sqrt((C_1 + |b_x|)^2 + (2 C_2 + d)^2)``; both must give ``|cos q2| <= _COS_LIMIT``.
    """
    m1, m2 = draw(_pair((paper.m1, paper.m2), 0.2, 5.0))
    l1, l2 = draw(_pair((paper.l1, paper.l2), 0.2, 0.45))
    bound = constraint.bound()
    r_low = math.sqrt(max(l1**2 + l2**2 - 2 * l1 * l2 * _COS_LIMIT, 0.0))
    r_high = math.sqrt(l1**2 + l2**2 + 2 * l1 * l2 * _COS_LIMIT)
    kept = Robot(m1, m2, l1, l2, paper.base)
    if _reachable(kept, bound, r_low, r_high) and not draw(_BOOLEANS):
        return kept
    bx = draw(_floats(-0.5, 0.5)) * bound[0]
    d_high = math.sqrt(max(r_high**2 - (bound[0] + abs(bx)) ** 2, 0.0)) - 2 * bound[1]
    if d_high > 1.02 * r_low:
        d = draw(_floats(1.01 * r_low, 0.99 * d_high))
        return Robot(m1, m2, l1, l2, (bx, -(bound[1] + d)))
    # These links cannot reach the whole region: scale the paper's arm and base to it.
    scale = max(1.0, 1.6 * float(np.max(bound)) / 0.15)
    return Robot(m1, m2, 0.3 * scale, 0.3 * scale, (0.0, -0.35 * scale))


def _reachable(robot: Robot, bound: np.ndarray, r_low: float, r_high: float) -> bool:
    base = np.asarray(robot.base)
    nearest = np.clip(base, -bound, bound)
    corners = np.array([[sx * bound[0], sy * bound[1]] for sx in (-1, 1) for sy in (-1, 1)])
    far = float(np.max(np.linalg.norm(corners - base, axis=1)))
    return r_low < float(np.linalg.norm(nearest - base)) and far < r_high


@st.composite
def scenarios(
    draw: st.DrawFn, base: Scenario, law: str | None = None, inside_region: bool = False
) -> Scenario:
    """Valid scenarios around ``base``, with the adaptation law ``law`` (default: the base's).

    Varies the constraint shape, the reference, the robot and its base, the gains, the initial
    position anywhere in the box the base's design admits (:meth:`Design.start_box`: ``|x_i(0)|
    < kc_i(0)`` for the paper's design; near its edge included; the base's own start, or the
    box's centre if the base's start lies outside the drawn box; with ``inside_region`` only
    inside the region as stated, see :func:`initial_position`), the initial velocity and the
    initial estimate ``theta_hat(0)`` near or far from the true masses.
    """
    constraint = draw(constraints(base.constraint))
    reference = references(draw, constraint, base.reference)
    robot = robots(draw, constraint, base.robot)
    theta = robot.theta
    theta_hat0 = draw(_ESTIMATES)
    velocity = draw(_pair(base.initial_velocity, -1.0, 1.0))
    elbow = draw(_elbows(base.elbow))
    drawn_gains = draw(gains(base.gains))
    centre, half = DESIGNS[base.design].start_box(Parts(constraint, reference, base.horizon))
    own = np.asarray(base.initial_position)
    start = own if np.all(np.abs(own - centre) < half) else centre
    return Scenario(
        robot=robot,
        theta_hat0=base.theta_hat0
        if theta_hat0 is None
        else (float(theta_hat0[0] * theta[0]), float(theta_hat0[1] * theta[1])),
        initial_position=initial_position(draw, constraint, start, centre, half, inside_region),
        initial_velocity=velocity,
        elbow=elbow,
        constraint=constraint,
        reference=reference,
        gains=drawn_gains,
        law=law or base.law,
        design=base.design,
        horizon=base.horizon,
    )


#: Fractions of the way to an edge: a few next to it, or anywhere.
_EDGE = st.sampled_from([0.9, 0.99, 0.999, 0.9999, -0.9, -0.99, -0.999, -0.9999]) | st.floats(
    -0.9999, 0.9999
)
_EDGES = st.tuples(_EDGE, _EDGE)
#: ``theta_hat(0)`` as multiples of the true masses: within 1 % of them, or far from them.
_FACTOR = st.floats(-0.01, 0.01).map(lambda d: 1 + d) | st.floats(-1.0, 3.0)
_ESTIMATES = st.just(None) | st.tuples(_FACTOR, _FACTOR)


@functools.lru_cache(maxsize=4)
def _elbows(elbow: int) -> st.SearchStrategy[int]:
    return st.sampled_from([elbow, -elbow])


#: Where ``x(0)`` is drawn: the base's start, fractions of the design's box, or, for the limits
#: (41), fractions of the box's chords within the ellipse.
_STARTS = st.sampled_from(("origin", "box", "inside the ellipse"))
_STARTS_INSIDE = st.sampled_from(("origin", "inside the ellipse"))


def initial_position(
    draw: st.DrawFn,
    constraint: Constraint,
    start: Array,
    centre: Array,
    half: Array,
    inside_region: bool = False,
) -> tuple[float, float]:
    """``x(0)``: ``start``, or anywhere in the design's box ``|x(0) - centre| < half`` (for the
    paper's design (33), ``|x_i(0)| < kc_i(0)``), near its edges too; for the limits (41) also
    inside the part of the box within the ellipse the region is stated to be, near its edge too.

    (33) admits starts outside the ellipse, where ``region`` is not judged; a search for a
    run that leaves the region must start inside it, which box fractions reach only by chance.
    With ``inside_region``, only starts inside the region as stated (the box is the region for
    every other constraint). Shrinks toward ``start``.
    """
    ellipse = isinstance(constraint, EllipseConstraint)
    where = draw(_STARTS_INSIDE if inside_region and ellipse else _STARTS)
    if where == "origin":
        return float(start[0]), float(start[1])
    f = np.asarray(draw(_EDGES))
    box = centre + f * half
    if where == "box" or not isinstance(constraint, EllipseConstraint):
        return float(box[0]), float(box[1])
    a1, a2 = constraint.semi_axes
    x1 = float(box[0])
    chord = a2 * math.sqrt(max(0.0, 1.0 - (x1 / a1) ** 2))
    low, high = max(centre[1] - half[1], -chord), min(centre[1] + half[1], chord)
    if not low < high:
        return float(start[0]), float(start[1])
    return x1, float((low + high) / 2 + f[1] * (high - low) / 2)


#: Where the sampled states put each axis' barrier variable ``xi_i``, as a fraction of the way
#: to the barrier on its side. The proof's inequalities are tight, and a wrong term shows,
#: in bands a uniform draw almost never hits: near ``z_i = 0`` (``rho`` and the damping share
#: fall like ``xi^4`` and ``xi^2`` while an error in ``alpha`` or ``alpha_dot`` falls only like
#: ``xi``: a defect shows only where both ``|xi_i| < ~0.02``), and near the barrier (``g`` and
#: ``V1`` grow like ``1 / (1 - |xi|)``). The finite differences of ``proof_steps`` need room
#: along the flow, so the barrier band stops at ``|xi| = 1 - 1e-4``.
XI_BANDS = ("uniform", "near zero", "zero", "near the barrier")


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
    """The fraction of the way to the barrier that ``band`` (:data:`XI_BANDS`) puts ``xi_i`` at,
    for a ``magnitude`` in ``[0, 1]`` and a ``sign`` of +-1."""
    if band == "zero":
        return 0.0
    if band == "near zero":
        return sign * float(10.0 ** (-8.0 + 6.3 * magnitude))  # 1e-8 ... 0.02
    if band == "near the barrier":
        return sign * (1.0 - float(10.0 ** (-4.0 + 2.3 * magnitude)))  # 0.98 ... 0.9999
    return sign * 0.98 * magnitude


def states_from_units(scenario: Scenario, table: Array) -> SampledStates:
    """The states a unit table (rows by :data:`STATE_UNITS`) describes for ``scenario``.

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
        alpha = kernel_alpha(scenario, t, np.column_stack((q, qdot, theta_hat)))
        v = np.sign(table[:, 4:6]) * 10.0 ** (-8.0 + 6.0 * np.abs(table[:, 4:6]))
        wanted = np.linalg.solve(robot.jacobian(q), (alpha + v)[..., None])[..., 0]
        qdot = np.where(near[:, None], wanted, qdot)
    return SampledStates(t, np.column_stack((q, qdot, theta_hat)))


@st.composite
def sampled_states(draw: st.DrawFn, scenario: Scenario, count: int = 4) -> SampledStates:
    """States inside the barrier's domain at times within the horizon, where the proof is tight.

    Each axis' ``xi_i`` falls in one of :data:`XI_BANDS`, drawn for each axis independently
    (so both axes near zero, one near zero and one near the barrier, ...); ``v`` is placed near
    0 or the joint rates drawn freely (up to 3 rad/s) with even odds; ``theta_hat`` spans
    ``[-2, 8]`` kg (:func:`states_from_units`).
    """
    unit = st.floats(0.0, 1.0)
    sign = st.sampled_from([1.0, -1.0])
    rows = []
    for _ in range(count):
        bands = (draw(st.sampled_from(XI_BANDS)), draw(st.sampled_from(XI_BANDS)))
        fraction = [xi_fraction(b, draw(unit), draw(sign)) for b in bands]
        small_v = draw(st.booleans())
        velocity = [draw(st.floats(-1.0, 1.0)) for _ in range(2)]
        estimate = [draw(st.floats(-0.25, 1.0)) for _ in range(2)]
        rows.append([draw(unit), *fraction, float(small_v), *velocity, *estimate])
    return states_from_units(scenario, np.array(rows))
