"""Lemma 1's premises for a design's shape ``E``, proved on the open interval of ``xi``.

A design's ``V1 = sum_i E(xi_i)`` meets Lemma 1 when ``E(0) = 0``, ``E > 0`` and ``xi E'(xi) >
0`` for ``xi != 0``, ``E'`` is ``dE/dxi`` (so that the coupling ``g = -E'/k`` cancels the cross
term of (27)), and, for a design that claims a barrier, ``E -> inf`` as ``|xi| -> 1``. Each is
decided from the design's own ``shape`` and ``shape_slope`` (:func:`prove_shape`):

- ``E(0) = 0``: a ball evaluation at the exact 0.
- The signs, on ``|xi| <= 1 - BARRIER_END`` (or ``|xi| <= NO_BARRIER_RANGE`` without a barrier), by
  branch-and-bound on jets: a box away from 0 is proved by the balls of ``E`` and ``xi E'``; a
  box that holds 0 by ``E'(0) = 0`` exactly and ``E'' > 0`` on the box (the jet's slope), since
  then ``E'(xi) = xi E''(c)`` and ``E(xi) = xi c E''(c')`` with ``c`` between 0 and ``xi``.
- The ends ``1 - BARRIER_END <= |xi| < 1``: ``E'`` of the design's code on sympy symbols at ``xi =
  +-(1 - g)`` is a rational function of ``g``; times ``g^p`` (``p`` its pole order at ``g = 0``)
  it is a rational ``h(g)`` continuous on ``[0, BARRIER_END]``, whose sign is proved there by
  branch-and-bound. Then ``xi E' > 0`` on the end, ``E`` grows toward the barrier (so ``E > 0``),
  and with ``p >= 1``, ``E(1 - g) >= E(1 - BARRIER_END) + min h int_g^BARRIER_END s^-p ds -> inf``.
- ``E' = dE/dxi``: an identity of sympy on the design's code on a symbol whose domain is the
  interval; where the code's branches cannot be decided on it, or the identity fails, a
  counter-point is looked for in balls at :data:`CONSISTENCY_POINTS` exact points (the jet's
  slope of ``E`` against the ball of ``E'``).

Derivation: docs/explanation/proofs.md.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import numpy as np
import sympy as sp
from flint import arb
from numpy.typing import NDArray

from controller.designs import Design
from verification.proofs._balls import Jet, Undecided, ball, first, leaf, objects, precision
from verification.proofs._bisect import EVALUATION_ERRORS, Examined, bisect
from verification.proofs._result import (
    NOT_PROVED,
    PROVED,
    REFUTED,
    CounterPoint,
    Interval,
    Proof,
    ProofStatus,
)
from verification.proofs._symbolic import Symbolic, evaluate_expression, expression

Array = NDArray[np.float64]

#: Working precision of the shapes' balls, in bits.
SHAPE_PRECISION = 128
#: The width of each end ``1 - BARRIER_END <= |xi| < 1`` decided by the rational form of ``E'``: a
#: power of 2, so that ``1 - BARRIER_END`` is exact.
BARRIER_END = 2.0**-10
#: The interval ``|xi| <= NO_BARRIER_RANGE`` a design without a barrier is proved on (that of
#: :func:`controller.designs.check_design`).
NO_BARRIER_RANGE = 3.0
#: Widest box of ``xi`` (or of ``g`` at an end) not split further.
SHAPE_MIN_WIDTH = 2.0**-20
#: The points ``k / CONSISTENCY_POINTS`` of the interval at which ``E' = dE/dxi`` is looked at
#: in balls when sympy cannot decide it.
CONSISTENCY_POINTS = 1024

_XI = sp.Symbol("xi", real=True)
_GAP = sp.Symbol("g", real=True)


def _jet(design_function: Callable[[Any], Any], value: arb) -> Jet:
    """The design's function at a ball, as a jet with slope ``d/dxi``."""
    out: Any = first(design_function(objects([Jet(value, [arb(1)])])))
    if isinstance(out, Jet):
        return out
    return Jet(arb(float(out)), [arb(0)])


def _signs_examined(design: Design) -> Callable[[Array], Examined]:
    """``E > 0`` and ``xi E' > 0`` on a box of ``xi`` that excludes 0, or by ``E'(0) = 0``,
    ``E'' > 0`` on a box that holds it."""

    def examine(box: Array) -> Examined:
        low, high = box[0]
        slope = _jet(design.shape_slope, ball(low, high))
        if low > 0 or high < 0:
            side = 1 if low > 0 else -1
            shape = leaf(_jet(design.shape, ball(low, high)))
            proved = bool(side * leaf(slope) > 0 and shape > 0)
            return Examined(proved, reason="" if proved else "E or xi E' not > 0 on the box")
        at_zero = leaf(_jet(design.shape_slope, arb(0)))
        curvature = leaf(slope.slopes[0])
        proved = bool(at_zero.is_zero() and curvature > 0)
        return Examined(proved, reason="" if proved else "E'(0) != 0 or E'' not > 0 on the box")

    return examine


def _signs_refuted(design: Design) -> Callable[[Array], CounterPoint | None]:
    """At a box's ends and centre: ``xi E'(xi)`` or ``E(xi)`` whose ball excludes ``> 0``."""

    def refute(box: Array) -> CounterPoint | None:
        low, high = box[0]
        for x in (float(low + (high - low) / 2), float(low), float(high)):
            if x == 0:
                continue
            where = (Interval("xi", x, x),)
            try:
                product = arb(x) * leaf(_jet(design.shape_slope, arb(x)))
                shape = leaf(_jet(design.shape, arb(x)))
            except EVALUATION_ERRORS:
                continue
            if product <= 0:
                return CounterPoint(where, "xi E'(xi)", "> 0", product.str(radius=True))
            if shape <= 0:
                return CounterPoint(where, "E(xi)", "> 0", shape.str(radius=True))
        return None

    return refute


def _symbolic(design_function: Callable[[Any], Any], xi: sp.Expr, domain: Any) -> sp.Expr:
    return expression(first(design_function(objects([Symbolic(xi, domain)]))))


def _end_form(design: Design, side: int) -> tuple[sp.Expr, int] | str:
    """``(h(g), p)`` with ``side g^p E'(side (1 - g)) = h(g)`` rational and finite at ``g = 0``,
    or why the end has no such form."""
    domain = (_GAP, sp.Interval.Lopen(0, sp.Rational(BARRIER_END)))
    try:
        slope = _symbolic(design.shape_slope, side * (1 - _GAP), domain)
    except (Undecided, TypeError, ValueError) as error:
        return f"E' at the end is not an expression of the gap g: {error}"
    form = sp.cancel(sp.together(slope))
    numerator, denominator = sp.fraction(form)
    if not (numerator.is_polynomial(_GAP) and denominator.is_polynomial(_GAP)):
        return f"E' at the end is not a rational function of the gap g: {form}"
    if (numerator.free_symbols | denominator.free_symbols) - {_GAP}:
        return f"E' at the end depends on more than the gap g: {form}"
    pole = min(m[0] for m in sp.Poly(denominator, _GAP).monoms())
    return sp.cancel(side * _GAP**pole * form), pole


def _end_proof(design: Design) -> tuple[ProofStatus, str, int, CounterPoint | None, bool]:
    """Both ends by their rational form: status, detail, boxes, counter-point, and whether
    ``E -> inf`` there (each end's pole order at least 1)."""
    details, boxes, unbounded = [], 0, True
    for side in (1, -1):
        form = _end_form(design, side)
        if isinstance(form, str):
            return NOT_PROVED, form, boxes, None, False
        h, pole = form

        def examine(box: Array, h: sp.Expr = h) -> Examined:
            value = leaf(evaluate_expression(h, {_GAP: ball(*box[0])}))
            return Examined(bool(value > 0), reason=f"h(g) in {value.str(radius=True)}")

        def refute(box: Array, h: sp.Expr = h, side: int = side) -> CounterPoint | None:
            g = float(box[0, 0] + (box[0, 1] - box[0, 0]) / 2)
            value = leaf(evaluate_expression(h, {_GAP: arb(g)}))
            if g > 0 and value < 0:
                where = (Interval("xi", side * (1 - g), side * (1 - g)),)
                return CounterPoint(where, "xi E'(xi) g^p", "> 0", value.str(radius=True))
            return None

        search = bisect([np.array([[0.0, BARRIER_END]])], examine, refute, SHAPE_MIN_WIDTH)
        boxes += search.boxes
        if search.status != PROVED:
            return search.status, search.reason, boxes, search.counterpoint, False
        unbounded = unbounded and pole >= 1
        details.append(f"g^{pole} E'(xi) = {sp.factor(h)} at xi = {side:+d} (1 - g)")
    return PROVED, "; ".join(details), boxes, None, unbounded


def _bounded_at_end(design: Design) -> CounterPoint | None:
    """A ball of ``E`` over a closed end ``[1 - BARRIER_END, 1]`` that is finite: ``E`` is bounded
    toward that barrier, which it claims."""
    for side in (1, -1):
        end = ball(1 - BARRIER_END, 1.0) * side
        try:
            value = leaf(_jet(design.shape, end))
        except EVALUATION_ERRORS:
            continue
        if value.is_finite():
            where = (
                Interval(
                    "xi",
                    min(side * (1 - BARRIER_END), side * 1.0),
                    max(side * (1 - BARRIER_END), side),
                ),
            )
            return CounterPoint(where, "E(xi)", "-> inf", value.str(radius=True))
    return None


def _consistency(design: Design, edge: float) -> tuple[ProofStatus, str, CounterPoint | None]:
    """``E' = dE/dxi`` on ``|xi| < edge``: an identity, or a certified counter-point."""
    domain = (_XI, sp.Interval.open(-edge, edge))
    try:
        shape = _symbolic(design.shape, _XI, domain)
        slope = _symbolic(design.shape_slope, _XI, domain)
    except (Undecided, TypeError, ValueError) as error:
        reason = f"the code's branches are not one expression on the interval ({error})"
    else:
        if sp.simplify(sp.diff(shape, _XI) - slope) == 0:
            return PROVED, f"d/dxi ({shape}) - ({slope}) = 0 identically", None
        reason = "d/dxi E - E' is not identically 0"
    for k in range(-CONSISTENCY_POINTS + 1, CONSISTENCY_POINTS):
        x = edge * k / CONSISTENCY_POINTS
        try:
            derivative = leaf(_jet(design.shape, arb(x)).slopes[0])
            slope_ball = leaf(_jet(design.shape_slope, arb(x)))
        except EVALUATION_ERRORS:
            continue
        difference = slope_ball - derivative
        if not difference.contains(0):
            where = (Interval("xi", x, x),)
            return REFUTED, reason, CounterPoint(where, "E' - dE/dxi", "= 0", difference.str())
    return NOT_PROVED, f"{reason}; no counter-point at {2 * CONSISTENCY_POINTS - 1} points", None


def prove_shape(design: Design) -> tuple[Proof, ...]:
    """Lemma 1's premises for ``design``: ``E(0) = 0``; ``E > 0`` and ``xi E' > 0`` off 0;
    ``E' = dE/dxi``; and ``E -> inf`` as ``|xi| -> 1`` if it claims a barrier.

    On ``(-1, 1)`` for a design with a barrier, on ``[-NO_BARRIER_RANGE, NO_BARRIER_RANGE]``
    without one.

    Returns
    -------
    tuple of Proof
        One per premise, in that order.
    """
    with precision(SHAPE_PRECISION):
        return _prove_shape(design)


def _prove_shape(design: Design) -> tuple[Proof, ...]:
    name, barrier = design.name, design.has_barrier
    edge = 1.0 if barrier else NO_BARRIER_RANGE
    region = (Interval("xi", -edge, edge, barrier, barrier),)
    proofs = []

    start = time.perf_counter()
    zero = leaf(_jet(design.shape, arb(0)))
    status: ProofStatus = PROVED if zero.is_zero() else REFUTED
    if status == REFUTED and zero.contains(0):
        status = NOT_PROVED
    proofs.append(
        Proof(
            f"Lemma 1, design {name}: E(0) = 0",
            status,
            (Interval("xi", 0.0, 0.0),),
            "ball evaluation of the design's shape at the exact 0 (python-flint arb)",
            1,
            None,
            time.perf_counter() - start,
            f"E(0) = {zero.str(radius=True)}",
            counterpoint=CounterPoint((Interval("xi", 0.0, 0.0),), "E(0)", "= 0", zero.str())
            if status == REFUTED
            else None,
        )
    )

    start = time.perf_counter()
    inner = edge - BARRIER_END if barrier else edge
    search = bisect(
        [np.array([[-inner, 0.0]]), np.array([[0.0, inner]])],
        _signs_examined(design),
        _signs_refuted(design),
        SHAPE_MIN_WIDTH,
    )
    status, boxes, counterpoint = search.status, search.boxes, search.counterpoint
    detail = f"on |xi| <= {inner!r}: E > 0 and xi E' > 0 off 0 on every box"
    unbounded = False
    if status == PROVED and barrier:
        end_status, end_detail, end_boxes, counterpoint, unbounded = _end_proof(design)
        status, boxes = end_status, boxes + end_boxes
        detail += f"; at the ends 1 - {BARRIER_END:g} <= |xi| < 1: " + (
            f"{end_detail}, so xi E' > 0 and E increasing toward the barrier"
            if status == PROVED
            else end_detail
        )
    elif status != PROVED:
        detail = search.reason
    stuck = None
    if status == NOT_PROVED and search.status == NOT_PROVED and search.box is not None:
        stuck = (Interval("xi", float(search.box[0, 0]), float(search.box[0, 1])),)
    proofs.append(
        Proof(
            f"Lemma 1, design {name}: E(xi) > 0 and xi E'(xi) > 0 for xi != 0",
            status,
            region,
            "branch-and-bound in arb balls of the design's shape and slope as jets (E'' at "
            "0); the ends by sympy's rational form of E' in the gap g = 1 - |xi|",
            boxes,
            SHAPE_MIN_WIDTH,
            time.perf_counter() - start,
            detail,
            counterpoint=counterpoint if status == REFUTED else None,
            stuck=stuck,
        )
    )

    start = time.perf_counter()
    status, detail, counterpoint = _consistency(design, edge)
    proofs.append(
        Proof(
            f"Lemma 1, design {name}: E' = dE/dxi",
            status,
            region,
            "sympy identity of the design's shape and slope on a symbol of the interval; else "
            "arb jets at exact points",
            1,
            None,
            time.perf_counter() - start,
            detail,
            counterpoint=counterpoint,
        )
    )

    if barrier:
        start = time.perf_counter()
        bounded = _bounded_at_end(design)
        if unbounded and proofs[-1].status == PROVED:
            status = PROVED
            detail = "E' has a pole of order >= 1 at each end with g^p E' >= min h > 0, and E' = "
            detail += (
                f"dE/dxi: E(1 - g) >= E(1 - {BARRIER_END:g}) + min h int_g^{BARRIER_END:g} s^-p ds "
                "-> inf"
            )
        elif bounded is not None:
            status, detail = REFUTED, "E is bounded on a closed end of the interval"
        else:
            status, detail = NOT_PROVED, "the ends have no rational form of E' with a pole"
        proofs.append(
            Proof(
                f"Lemma 1, design {name}: E(xi) -> inf as |xi| -> 1",
                status,
                region,
                "pole order of sympy's rational form of E' at the ends, with its sign proved "
                "in arb balls; refuted by a finite ball of E over a closed end",
                proofs[1].boxes,
                SHAPE_MIN_WIDTH,
                time.perf_counter() - start,
                detail,
                counterpoint=bounded if status == REFUTED else None,
            )
        )
    return tuple(proofs)
