"""A validated integrator on Arb balls: Lohner's method with a QR-factored parallelepiped.

:func:`enclose` encloses every solution of ``y' = f(t, y)`` from a box of balls, with
python-flint's outward rounding; :func:`verification.rechecks.certify` runs it on
``controller/``'s closed loop. The set at ``t_k`` is ``{c + A r : r in R}`` (doubles ``c``,
``A``; balls ``R`` that hold 0). A step of ``h`` takes an a priori box by Picard-Lindelof,
the centre's Taylor series of order ``order`` with its Lagrange remainder on that box (of
order 2 with the union of the branches' ``y''`` where the field has a kink on the box), the
flow's linearisation ``I + h [J] W`` (Gronwall) for the rest of the set, narrowed to
``I + h J(t_k, [Y_k]) + h^2 / 2 [Phi'']`` where the field is twice differentiable on the box,
and a QR re-factoring against wrapping. The derivation, and why each step control is what it is:
``docs/explanation/certification.md``.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from verification.rechecks._tape import Kink, Tape, union

Array = NDArray[np.float64]

#: The width a step may add to the enclosure, per component, beyond the spread the set's own
#: width causes (which no step size changes; ``max_width`` bounds it), while the set is
#: narrower than ``tolerance / relative``: 1e-10. The flow amplifies a width the longer, the
#: earlier it is added, by ``dw/dt ~ |J'| w^2`` where the Jacobian's range over the set decides
#: (a width that doubles its own growth rate): the first steps' widths decide how far the
#: enclosure can follow. 10^4 steps at 1e-10 add 1e-6 (rad, rad/s, kg).
ENCLOSE_TOLERANCE = 1e-10
#: The width a step may add, as a fraction of the set's width, once that is more than the
#: absolute ``tolerance``: 1e-3, so that a step's own error grows the set by at most 0.1 %, and
#: 10^3 steps by at most e-fold beyond what the flow does to it; holding a wide set to an
#: absolute 1e-10 would take steps that leave the flow's growth of it as it is.
ENCLOSE_RELATIVE = 1e-3
#: The Taylor order of a step where the field is smooth on the step's box: the remainder
#: falls as ``h^(order + 1)``, and order 10 lets the steps be limited by the set's spread
#: (which falls only as ``h^2``), not by the remainder.
ENCLOSE_ORDER = 10
#: Bits of the balls' midpoints: 64, eleven more than a double's, so that the rounding
#: (2^-64 relative) stays far below any tolerance above.
ENCLOSE_PRECISION = 64
#: The longest step, in s: the reference's and the limits' period is 4 pi s; 2e-2 s keeps
#: the time span of a step's box short next to it.
ENCLOSE_MAX_STEP = 2e-2
#: The shortest step, in s: 1e-9, so that a step still moves ``t`` (about 1e-16 s at 30 s)
#: by far more than the spacing of doubles.
ENCLOSE_MIN_STEP = 1e-9


@dataclass(frozen=True)
class Tube:
    """An enclosure of every solution: boxes at the step ends and over each step.

    ``lower``, ``upper`` have shape ``(n + 1, d)`` at the times ``t``; ``step_lower``,
    ``step_upper`` shape ``(n, d)``, holding the solutions on ``[t[k], t[k + 1]]``.
    ``stopped`` says why the enclosure ended before ``until`` (empty if it did not).
    """

    t: Array
    lower: Array
    upper: Array
    step_lower: Array
    step_upper: Array
    stopped: str


@dataclass(frozen=True)
class Step:
    """One step's end: the time, the hull of the set there, the box over the step and the
    method of its centre (``Taylor`` or ``order 2 across a kink``)."""

    t: float
    box: list[Any]
    over: list[Any]
    method: str


def _rad(x: Any) -> float:
    return float(x.rad()) if x.is_finite() else math.inf


def _finite(balls: Sequence[Any]) -> bool:
    return all(b.is_finite() for b in balls)


def width(box: Sequence[Any]) -> float:
    """The largest diameter of a box of balls."""
    return max(2.0 * _rad(b) for b in box)


@dataclass
class _Set:
    """``{c + A r : r in R}`` at ``t``: doubles ``c``, ``A`` and balls ``R`` that hold 0."""

    t: float
    c: Array
    A: Array
    R: list[Any]

    def hull(self) -> list[Any]:
        import flint

        box = flint.arb_mat(self.A.tolist()) * flint.arb_mat([[r] for r in self.R])
        return [box[i, 0] + float(self.c[i]) for i in range(len(self.c))]


def _inflated(x: Any, share: float) -> Any:
    import flint

    return x + flint.arb(0, share * float(x.rad()) + 1e-15 * (1.0 + abs(float(x.mid()))))


class _Lohner:
    """The steps of the method of the module docstring on one tape of the field."""

    def __init__(
        self, field: Tape, order: int, tolerance: float, relative: float, min_step: float
    ) -> None:
        import flint

        self._field, self._order = field, order
        self._tolerance, self._relative, self._min_step = tolerance, relative, min_step
        self._flint = flint

    def _a_priori(self, span: Any, reach: Any, box: list[Any], guess: list[Any]) -> Any:
        """A box holding every solution from ``box`` over ``span``; ``None`` if none is found."""
        for _ in range(4):
            try:
                f = union(self._field.values([span, *guess]))
            except ValueError:  # too many paths: a box this wide encloses nothing
                return None
            if not _finite(f):
                return None
            image = [y + reach * v for y, v in zip(box, f, strict=True)]
            if all(g.contains_interior(i) for g, i in zip(guess, image, strict=True)):
                return self._narrowed(span, reach, box, image)
            guess = [_inflated(i.union(g), 0.5) for i, g in zip(image, guess, strict=True)]
        return None

    def _narrowed(self, span: Any, reach: Any, box: list[Any], step: list[Any]) -> list[Any]:
        """``step``, which holds every solution over the step, narrowed by Picard's operator.

        The solutions stay in ``step``, so their slopes lie in ``f(span, step)`` and they lie
        in ``box + [0, h] f(span, step)`` too: twice, each intersected with the last. A
        narrower box meets fewer of the field's kinks and narrows every enclosure on it.
        """
        for _ in range(2):
            try:
                f = union(self._field.values([span, *step]))
            except ValueError:
                return step
            if not _finite(f):
                return step
            image = [y + reach * v for y, v in zip(box, f, strict=True)]
            step = [s.intersection(i) for s, i in zip(step, image, strict=True)]
        return step

    def _taylor(self, time: Any, state: list[Any], order: int) -> list[list[Any]]:
        """The Taylor coefficients of the solutions through ``state`` at ``time``, to ``order``.

        By Picard's iteration on power series, each of which fixes one more coefficient.

        Raises
        ------
        Kink
            Where the field is not smooth on the balls.
        """
        flint = self._flint
        series, before = flint.arb_series, flint.ctx.cap
        clock = series([time, 1])
        y = [series([v]) for v in state]
        try:
            for length in range(2, order + 2):
                flint.ctx.cap = length
                f = self._field.series([clock, *y])
                y = [
                    series([v]) + series([g]).integral()
                    if not isinstance(g, series)
                    else series([v]) + g.integral()
                    for v, g in zip(state, f, strict=True)
                ]
        finally:
            flint.ctx.cap = before
        return [[v[k] for k in range(order + 1)] for v in y]

    def step(self, s: _Set, h: float) -> tuple[_Set, list[Any], float, str] | str:
        """One step from ``s`` of at most ``h``.

        Returns the set after it, the step's box, the next ``h`` and the centre's method; or
        why no step could be taken.
        """
        flint = self._flint
        arb = flint.arb
        box, t = s.hull(), arb(s.t)
        a = flint.arb_mat(s.A.tolist())
        n = len(s.R)
        size = np.array([float(abs(r).upper()) for r in s.R])
        centre = [arb(float(v)) for v in s.c]
        try:
            f0 = union(self._field.values([t, *box]))
        except ValueError:
            return f"the enclosure at t = {s.t:.6g} s reaches more branches than can be followed"
        if not _finite(f0):
            return f"the field is undefined on the enclosure at t = {s.t:.6g} s"
        try:
            coefficients: list[list[Any]] | None = self._taylor(t, centre, self._order)
        except Kink:
            coefficients = None
        try:  # the field's jets at t_k on the set's hull: its own spread, and (27)'s first term
            at_start: list[Any] | None = self._field.jets([t, *box])
        except ValueError:
            at_start = None
        intrinsic = self._intrinsic(at_start, a, size)
        tolerance = max(self._tolerance, self._relative * float(np.max(size)))
        while True:
            t1 = float(s.t + h)
            if not h >= self._min_step or t1 <= s.t:
                return (
                    f"no step of {self._min_step:g} s or longer has an a priori enclosure at "
                    f"t = {s.t:.6g} s"
                )
            span, length = t.union(arb(t1)), arb(t1) - t
            reach = arb(0).union(length)
            guess = [_inflated(y + reach * v, 0.25) for y, v in zip(box, f0, strict=True)]
            step = self._a_priori(span, reach, box, guess)
            taken = self._centre(t, span, length, step, centre, coefficients) if step else None
            if step is None or taken is None:
                h *= 0.5
                continue
            u, jacobian, excess, order = taken
            flow, bound = self._flow(length, jacobian)
            if coefficients is not None:
                flow = self._second_order(flow, bound, at_start, span, step, length)
            moved = flow * a
            # The width the flow's interval part adds to the set, |R| times its radii: it
            # falls as h^2 (the Jacobian's range over a box of width about h |f|).
            spread = _spread(moved, size)
            # Of the spread, h * intrinsic comes with the set's width whatever h is: per unit
            # time it is the same for any step, so only the rest (the motion over the step,
            # which falls as h^2) is held to the tolerance.
            worst, power = max((excess, order + 1), (max(spread - h * intrinsic, 0.0), 2))
            if worst > 8.0 * tolerance and h > 2.0 * self._min_step:
                h *= max(0.2, 0.9 * (tolerance / worst) ** (1 / power))
                continue
            break
        middle = np.array([[float(moved[i, k].mid()) for k in range(n)] for i in range(n)])
        spread_of = np.linalg.norm(middle, axis=0) * size
        q, _ = np.linalg.qr(middle[:, np.argsort(-spread_of, kind="stable")])
        inverse = flint.arb_mat(q.tolist()).inv()
        c = np.array([float(v.mid()) for v in u])
        rest = flint.arb_mat([[v - float(m)] for v, m in zip(u, c, strict=True)])
        r = (inverse * moved) * flint.arb_mat([[v] for v in s.R]) + inverse * rest
        grown = 0.9 * (tolerance / max(worst, 1e-300)) ** (1 / power)
        method = "Taylor" if order > 1 else "order 2 across a kink"
        out = _Set(t1, c, q, [r[i, 0] for i in range(n)])
        return out, step, h * min(2.0, max(0.5, grown)), method

    def _intrinsic(self, at_start: list[Any] | None, a: Any, size: Array) -> float:
        """The spread per unit of step that the set's own width causes: ``sum_k rad((J A)_ik)
        |R_k|`` (its largest over ``i``) with ``J`` the field's Jacobian at ``t_k`` over the
        set's hull (from its jets ``at_start``), the part of ``h [J] A`` no shorter step
        narrows; 0 where it is undefined."""
        if at_start is None:
            return 0.0
        jacobian = _jacobian(at_start, len(size))
        if not all(_finite(row) for row in jacobian):
            return 0.0
        return _spread(self._flint.arb_mat(jacobian) * a, size)

    def _centre(
        self,
        start: Any,
        span: Any,
        length: Any,
        step: list[Any],
        centre: list[Any],
        coefficients: list[list[Any]] | None,
    ) -> tuple[list[Any], list[list[Any]], float, int] | None:
        """The centre's solution after the step, the field's Jacobian on the step's box, the
        width the remainder adds and the order used; ``None`` where the field is undefined.

        Of order :attr:`_order` where the field is smooth on the box, else of order 2 with the
        union of the branches' second derivatives.
        """
        try:
            jets = self._field.jets([span, *step])
        except ValueError:
            return None
        n = len(step)
        jacobian = _jacobian(jets, n)
        if not all(_finite(row) for row in jacobian):
            return None
        if coefficients is not None:
            try:
                last = self._taylor(span, step, self._order + 1)
            except Kink:
                last = None
            if last is not None and all(v[-1].is_finite() for v in last):
                power = length ** (self._order + 1)
                rest = [v[-1] * power for v in last]
                u = [
                    sum((c[k] * length**k for k in range(1, self._order + 1)), c[0]) + r
                    for c, r in zip(coefficients, rest, strict=True)
                ]
                return u, jacobian, max(_rad(r) for r in rest), self._order
        second = union(
            [
                [sum((g[i][k + 1] * f[k] for k in range(n)), g[i][0]) for i in range(n)]
                for f, g in jets
            ]
        )
        try:
            slope = union(self._field.values([start, *centre]))
        except ValueError:
            return None
        if not (_finite(second) and _finite(slope)):
            return None
        rest = [length * length / 2 * v for v in second]
        u = [c + length * v + r for c, v, r in zip(centre, slope, rest, strict=True)]
        return u, jacobian, max(_rad(r) for r in rest), 1

    def _flow(self, length: Any, jacobian: list[list[Any]]) -> tuple[Any, Any]:
        """Every matrix the flow's linearisation over the step can be: ``I + h [J] W``; and
        ``W``.

        ``W = I + [-d, d]`` entrywise with ``d = exp(h ||[J]||) - 1`` holds it over the step
        (Gronwall's bound on ``Phi' = M Phi``, ``M`` in ``[J]``).
        """
        flint, n = self._flint, len(jacobian)
        norm = functools.reduce(
            lambda a, b: a.max(b), (sum((abs(v) for v in row), flint.arb(0)) for row in jacobian)
        )
        spread = flint.arb(0, ((length * norm).exp() - 1).upper())
        w = flint.arb_mat([[int(i == k) + spread for k in range(n)] for i in range(n)])
        return _identity(flint, n) + flint.arb_mat(jacobian) * w * length, w

    def _second_order(
        self,
        flow: Any,
        bound: Any,
        at_start: list[Any] | None,
        span: Any,
        step: list[Any],
        length: Any,
    ) -> Any:
        """``flow`` narrowed by ``Phi(h) in I + h J(t_k, [Y_k]) + h^2 / 2 [Phi'']``.

        ``J(t_k, [Y_k])`` is from ``at_start``, the field's jets on the set's hull at ``t_k``.
        ``Phi''`` is enclosed on the step's box, from ``Phi`` in ``bound`` over the step, by
        the second coefficient of the variational equation's series; ``flow`` itself where the
        field is not twice differentiable on the box.
        """
        flint = self._flint
        series, before, n = flint.arb_series, flint.ctx.cap, len(step)
        if at_start is None or len(at_start) > 1:
            return flow
        try:
            slope = at_start[0][1]
            first = flint.arb_mat([[slope[i][k + 1] for k in range(n)] for i in range(n)])
            phi0 = [[series([bound[i, k]]) for k in range(n)] for i in range(n)]
            clock, y0 = series([span, 1]), [series([v]) for v in step]
            y, phi = y0, phi0
            for cap in (2, 3):
                flint.ctx.cap = cap
                f, g = self._field.series_jets([clock, *y])
                y = [a + series([v]).integral() if not isinstance(v, series) else a + v.integral()
                     for a, v in zip(y0, f, strict=True)]  # fmt: skip
                phi = [
                    [
                        phi0[i][k]
                        + sum((g[i][j + 1] * phi[j][k] for j in range(n)), series([0])).integral()
                        for k in range(n)
                    ]
                    for i in range(n)
                ]
        except Kink:
            return flow
        finally:
            flint.ctx.cap = before
        second = flint.arb_mat([[phi[i][k][2] * 2 for k in range(n)] for i in range(n)])
        narrow = _identity(flint, n) + first * length + second * (length * length / 2)
        if not all(narrow[i, k].is_finite() for i in range(n) for k in range(n)):
            return flow
        return flint.arb_mat(
            [[flow[i, k].intersection(narrow[i, k]) for k in range(n)] for i in range(n)]
        )


def _jacobian(jets: list[Any], n: int) -> list[list[Any]]:
    """The union over the paths of the field's Jacobian rows, from :meth:`Tape.jets`."""
    return [union([[g[i][k] for k in range(1, n + 1)] for _, g in jets]) for i in range(n)]


def _spread(moved: Any, size: Array) -> float:
    """The width ``moved``'s interval part adds to a set of radii ``size``: the largest over
    ``i`` of ``sum_k rad(moved_ik) |R_k|``."""
    n = len(size)
    return max(sum(_rad(moved[i, k]) * size[k] for k in range(n) if size[k]) for i in range(n))


def _identity(flint: Any, n: int) -> Any:
    return flint.arb_mat([[int(i == k) for k in range(n)] for i in range(n)])


def march(
    field: Tape,
    start: Sequence[Any],
    until: float,
    *,
    order: int = ENCLOSE_ORDER,
    tolerance: float = ENCLOSE_TOLERANCE,
    relative: float = ENCLOSE_RELATIVE,
    max_step: float = ENCLOSE_MAX_STEP,
    min_step: float = ENCLOSE_MIN_STEP,
) -> Iterator[Step | str]:
    """The steps of the enclosure from the balls ``start`` at ``t = 0`` until ``until``.

    ``field`` is a tape of ``f`` on ``[t, *y]``. Each item is a :class:`Step`, or the reason
    no further step could be taken (the last item then). The caller sets the precision.
    """
    c = np.array([float(v.mid()) for v in start])
    s = _Set(0.0, c, np.eye(len(c)), [v - float(m) for v, m in zip(start, c, strict=True)])
    lohner = _Lohner(field, order, tolerance, relative, min_step)
    h = max_step * 1e-2
    while s.t < until:
        taken = lohner.step(s, min(h, max_step, until - s.t))
        if isinstance(taken, str):
            yield taken
            return
        s, over, h, method = taken
        yield Step(s.t, s.hull(), over, method)


def enclose(
    function: Callable[[list[Any]], Sequence[Any]],
    start: Sequence[float | Any],
    until: float,
    *,
    order: int = ENCLOSE_ORDER,
    tolerance: float = ENCLOSE_TOLERANCE,
    relative: float = ENCLOSE_RELATIVE,
    max_step: float = ENCLOSE_MAX_STEP,
    min_step: float = ENCLOSE_MIN_STEP,
    precision: int = ENCLOSE_PRECISION,
) -> Tube:
    """Enclose every solution of ``y' = f(t, y)`` from ``start`` at ``t = 0`` until ``until``.

    Parameters
    ----------
    function
        ``f`` as a function of the list ``[t, *y]``, written with arithmetic, numpy's
        functions of object arrays, or ``controller/``'s code (see
        :class:`~verification.rechecks._tape.Tape`).
    start
        The initial state: doubles (exact) or balls.
    until
        The last time, in the field's unit.
    order, tolerance, relative, max_step, min_step, precision
        The Taylor order where the field is smooth, the width a step may add (absolute, and
        as a fraction of the set's width), the longest and shortest step, and the balls' bits
        (see the constants' comments).

    Returns
    -------
    Tube
        The boxes; ``stopped`` says why it ended early, if it did.

    Raises
    ------
    ValueError
        For an empty ``start`` or a negative ``until``.
    """
    import flint

    if not len(start) or not until >= 0:
        raise ValueError(f"enclose needs a state and until >= 0, got {len(start)} and {until!r}")
    before = flint.ctx.prec
    flint.ctx.prec = precision
    try:
        balls = [flint.arb(v) if isinstance(v, int | float) else v for v in start]
        tape = Tape(function, len(balls) + 1)
        boxes: list[Step] = [Step(0.0, balls, balls, "start")]
        stopped = ""
        for item in march(tape, balls, until, order=order, tolerance=tolerance,
                          relative=relative, max_step=max_step,
                          min_step=min_step):  # fmt: skip
            if isinstance(item, str):
                stopped = item
            else:
                boxes.append(item)
        return _tube(boxes, stopped)
    finally:
        flint.ctx.prec = before


def _tube(steps: list[Step], stopped: str) -> Tube:
    def bounds(boxes: list[list[Any]]) -> tuple[Array, Array]:
        d = len(steps[0].box)
        # A double's nearest to an endpoint, moved one ulp outward: the bounds still hold.
        lower = np.array([[float(b.lower()) for b in box] for box in boxes]).reshape(-1, d)
        upper = np.array([[float(b.upper()) for b in box] for box in boxes]).reshape(-1, d)
        return np.nextafter(lower, -np.inf), np.nextafter(upper, np.inf)

    lower, upper = bounds([s.box for s in steps])
    step_lower, step_upper = bounds([s.over for s in steps[1:]])
    t = np.array([s.t for s in steps])
    return Tube(t, lower, upper, step_lower, step_upper, stopped)
