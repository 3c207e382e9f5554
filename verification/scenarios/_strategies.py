"""Hypothesis strategies for valid scenarios: the paper's conditions hold by construction.

The conditions are Assumptions 1-3 and the design's start condition ((33) for the paper's
design).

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
from controller.designs import Parts, design_of
from verification.scenarios._space import (
    COS_LIMIT,
    DISTRIBUTION,
    NEAR_ESTIMATE,
    STATE_DISTRIBUTION,
    TORQUE_LIMIT,
    XI_BANDS,
    AlphaAt,
    SampledStates,
    fits,
    reachable,
    reference_room,
    span,
    states_from_units,
    xi_fraction,
)

Array = NDArray[np.float64]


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


_GAINS = DISTRIBUTION["gains"]


@functools.lru_cache(maxsize=16)
def gains(base: Gains) -> st.SearchStrategy[Gains]:
    """``lambda, Gamma, Kv, Kz`` from the paper's values to two decades around them."""
    return st.builds(
        Gains,
        lam=_vary(base.lam, *span(_GAINS["lam"])),
        Gamma=_pair(base.Gamma, *span(_GAINS["Gamma"])),
        Kv=_pair(base.Kv, *span(_GAINS["Kv"])),
        Kz=_pair(base.Kz, *span(_GAINS["Kz"])),
    )


@functools.lru_cache(maxsize=16)
def constraints(base: Constraint) -> st.SearchStrategy[Constraint]:
    """Boxes of varied size, the ellipse-derived limits (41) with varied axes, breathing boxes."""
    spec = DISTRIBUTION["constraint"]
    size = st.floats(*span(spec["size"]))
    share = st.floats(*span(spec["breathing_amplitude_fraction"]))
    rate = st.floats(*span(spec["breathing_rate"]))
    phase = st.floats(*span(spec["breathing_phase"]))
    breathing = st.builds(
        BreathingBox,
        mean=st.tuples(size, size),
        amplitude=st.tuples(share, share),
        rate=st.tuples(rate, rate),
        phase=st.tuples(phase, phase),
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


# Built once: Hypothesis validates a strategy object the first time it draws from it, which
# costs more than a simulation when the objects are made anew for every example.
_BOOLEANS = st.booleans()
_REFERENCE = DISTRIBUTION["reference"]
_FILL = st.floats(*span(_REFERENCE["fill"]))
_RATE = st.floats(*span(_REFERENCE["rate"])).filter(
    lambda w: abs(w) > _REFERENCE["rate"]["excluded"]
)
_PHASE = st.floats(*span(_REFERENCE["phase"]))
_CIRCLE_SHARE = st.floats(*span(_REFERENCE["circle_share"]))
_CURVE_SHARE = st.floats(*span(_REFERENCE["lissajous_share"]))
_SIGNED_UNIT = st.floats(*span(_REFERENCE["lissajous_center"]))


def references(draw: st.DrawFn, constraint: Constraint, paper: Reference) -> Reference:
    """A circle or Lissajous curve strictly inside the region at all times (Assumption 2).

    It is drawn with ``draw`` (a part of :func:`scenarios`).

    For a box the curve keeps ``|c_i| + A_i <= f room_i``; for an ellipse, a circle keeps
    ``|c| + R <= f min(a)`` and a Lissajous curve ``|c_i| + A_i <= f a_i / sqrt(2)``, with the
    fill fraction ``f < 0.98``, so a margin of at least 2 % remains.
    """
    r1, r2, ellipse = reference_room(constraint)
    if fits(paper, r1, r2) and not draw(_BOOLEANS):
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


def robots(draw: st.DrawFn, constraint: Constraint, paper: Robot) -> Robot:
    """Masses and lengths, and a base below the region from which all of it is reachable.

    They are drawn with ``draw`` (a part of :func:`scenarios`).

    With the base at ``(b_x, -(C_2 + d))``, ``|b_x| <= C_1``, the nearest point of the box
    ``|x_i| <= C_i`` is at distance ``d`` and the farthest corner at
    ``sqrt((C_1 + |b_x|)^2 + (2 C_2 + d)^2)``; both must give ``|cos q2| <= COS_LIMIT``.
    """
    spec = DISTRIBUTION["robot"]
    m1, m2 = draw(_pair((paper.m1, paper.m2), *span(spec["masses"])))
    l1, l2 = draw(_pair((paper.l1, paper.l2), *span(spec["lengths"])))
    bound = constraint.bound()
    r_low = math.sqrt(max(l1**2 + l2**2 - 2 * l1 * l2 * COS_LIMIT, 0.0))
    r_high = math.sqrt(l1**2 + l2**2 + 2 * l1 * l2 * COS_LIMIT)
    kept = Robot(m1, m2, l1, l2, paper.base)
    if reachable(kept, bound, r_low, r_high) and not draw(_BOOLEANS):
        return kept
    bx = draw(_floats(*span(spec["base_x_fraction"]))) * bound[0]
    d_high = math.sqrt(max(r_high**2 - (bound[0] + abs(bx)) ** 2, 0.0)) - 2 * bound[1]
    if d_high > 1.02 * r_low:
        d = draw(_floats(1.01 * r_low, 0.99 * d_high))
        return Robot(m1, m2, l1, l2, (bx, -(bound[1] + d)))
    # These links cannot reach the whole region: scale the paper's arm and base to it.
    scale = max(1.0, 1.6 * float(np.max(bound)) / 0.15)
    return Robot(m1, m2, 0.3 * scale, 0.3 * scale, (0.0, -0.35 * scale))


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
    velocity = draw(_pair(base.initial_velocity, *span(DISTRIBUTION["initial_velocity"])))
    elbow = draw(_elbows(base.elbow))
    drawn_gains = draw(gains(base.gains))
    limit = draw(torque_limits(base.torque_limit))
    centre, half = design_of(base).start_box(Parts(constraint, reference, base.horizon))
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
        torque_limit=limit,
    )


def torque_limits(
    base: tuple[float, float] | None,
) -> st.SearchStrategy[tuple[float, float] | None]:
    """The base's torque limit, or each axis' scaled within :data:`TORQUE_LIMIT`'s factors.

    Without a limit: none, drawing nothing (a search without limits is the one it was).
    Shrinks toward the base's limit.
    """
    if base is None:
        return st.just(None)
    low, high = span(TORQUE_LIMIT)
    factor = st.floats(low, high)
    scaled = st.tuples(factor, factor).map(lambda f: (base[0] * f[0], base[1] * f[1]))
    return st.just(base) | scaled


#: Fractions of the way to an edge: a few next to it, or anywhere.
_START = DISTRIBUTION["initial_position"]
_EDGE = st.sampled_from(
    [*_START["edge"]["values"], *(-v for v in _START["edge"]["values"])]
) | st.floats(*span(_START["anywhere"]))
_EDGES = st.tuples(_EDGE, _EDGE)
#: ``theta_hat(0)`` as multiples of the true masses: within 1 % of them, or far from them.
_FACTOR = st.floats(-NEAR_ESTIMATE, NEAR_ESTIMATE).map(lambda d: 1 + d) | st.floats(
    *span(DISTRIBUTION["theta_hat0"]["far"])
)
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
    """``x(0)``: ``start``, or anywhere in the design's box, near its edges too.

    The box is ``|x(0) - centre| < half`` (for the paper's design (33), ``|x_i(0)| < kc_i(0)``).
    For the limits (41), ``x(0)`` is also drawn inside the part of the box within the ellipse the
    region is stated to be, near its edge too.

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


@st.composite
def sampled_states(
    draw: st.DrawFn, scenario: Scenario, alpha: AlphaAt, count: int = 4
) -> SampledStates:
    """States in the barrier's domain at times within the horizon, where the proof is tight.

    ``alpha`` gives the stabilising function as the run computes it (for the law as run:
    :func:`verification.properties.kernel_alpha`).

    Each axis' ``xi_i`` falls in one of :data:`XI_BANDS`, drawn for each axis independently
    (so both axes near zero, one near zero and one near the barrier, ...); ``v`` is placed near
    0 or the joint rates drawn freely (up to 3 rad/s) with even odds; ``theta_hat`` spans
    ``[-2, 8]`` kg (:func:`states_from_units`).
    """
    unit = st.floats(*span(STATE_DISTRIBUTION["t"]))
    magnitude = st.floats(*span(STATE_DISTRIBUTION["band_magnitude"]))
    rate = st.floats(*span(STATE_DISTRIBUTION["rate"]))
    estimates = st.floats(*span(STATE_DISTRIBUTION["estimate"]))
    sign = st.sampled_from([1.0, -1.0])
    rows = []
    for _ in range(count):
        bands = (draw(st.sampled_from(XI_BANDS)), draw(st.sampled_from(XI_BANDS)))
        fraction = [xi_fraction(b, draw(magnitude), draw(sign)) for b in bands]
        small_v = draw(st.booleans())
        velocity = [draw(rate) for _ in range(2)]
        estimate = [draw(estimates) for _ in range(2)]
        rows.append([draw(unit), *fraction, float(small_v), *velocity, *estimate])
    return states_from_units(scenario, np.array(rows), alpha)
