"""Is a violation certain? Enclose the closed loop's solution rigorously until it shows one.

:func:`certify` integrates ``controller/``'s closed loop (:func:`controller.vector_field`,
recorded on a :class:`~verification.rechecks._tape.Tape`) from a counterexample's exact initial
state with a validated integrator on Arb balls, whose rounding python-flint guarantees, until
the enclosure of the property's margin lies below zero: the true solution of the equations
violates the property at that time, whatever the rounding and truncation errors.

The method (Lohner's, of order 2, with a QR-factored parallelepiped). At ``t_k`` the set of
states is ``Y_k = {c_k + A_k r : r in R_k}``: ``c_k`` a vector of doubles, ``A_k`` a matrix of
doubles, ``R_k`` a box of balls that holds 0 (so ``c_k`` lies in ``Y_k``). One step of
``h = t_{k+1} - t_k``:

1. *A priori enclosure* (Picard-Lindelof). A box ``B`` with ``[Y_k] + [0, h] f([t_k, t_{k+1}],
   B)`` inside ``B``'s interior holds every solution from ``Y_k`` on the whole step (they
   exist there and cannot leave ``B``: each is ``y(t_k) + int f``, and the integral lies in
   ``[0, h]`` times the hull of ``f`` on ``B``); so does the image, which becomes ``B``.
2. *Taylor with the remainder of order 2*. ``y(t_{k+1}) = y(t_k) + h f(t_k, y(t_k)) +
   int_{t_k}^{t_{k+1}} (t_{k+1} - s) y''(s) ds`` and the weight integrates to ``h^2 / 2``, so
   the last term lies in ``rho = h^2 / 2 y''([t_k, t_{k+1}], B)``, ``y'' = J f + df/dt``
   (``J = df/dy``, by forward differentiation on the tape).
3. *Mean value form* against wrapping. With ``T(y) = y + h f(t_k, y)``, ``T(y) - T(c_k)`` lies
   in ``S (y - c_k)`` for ``S = I + h J(t_k, [Y_k])``, and ``y - c_k`` in ``A_k R_k``: every
   solution lies in ``u + S A_k R_k`` with ``u = c_k + h f(t_k, c_k) + rho`` (balls).
4. *Re-factoring*. ``c_{k+1} = mid(u)``, ``A_{k+1}`` the ``Q`` of ``mid(S A_k)`` (columns
   ordered by how much of the set they carry), and ``R_{k+1} = (A_{k+1}^-1 S A_k) R_k +
   A_{k+1}^-1 (u - c_{k+1})`` with ``A_{k+1}^-1`` enclosed by Arb. The set turns with the
   flow instead of being boxed at every step, and ``R_{k+1}`` holds 0 again.

Why order 2 and no higher. ``controller/``'s field is piecewise: ``z_i > 0`` picks the active
limit, and the coupling (31) has a kink at ``z_i = 0`` (``dg/dz = -1/k_b^2`` or ``-1/k_a^2``).
It is continuous and piecewise smooth, hence Lipschitz: the solution is ``C^1`` with ``y''``
bounded, not ``C^2``, across ``z_i = 0``. The remainder of order 2 needs only that: where a
ball holds both sides, the tape follows both branches, and ``y''`` at almost every time is
one branch's ``J f + df/dt`` (on the switching surface itself the branches agree, and so do
their derivatives along it), so the union of the branches' values holds it; the mean value
form holds likewise with the union of their Jacobians. A Taylor term of order 3 would need
``y'''``, which does not exist at a crossing.

Step size: ``h`` is chosen so that the width ``rho`` adds, ``h^2 / 2 wid(y'')`` (about
``h^3 |y'''| / 2``), stays near ``tolerance``, between ``min_step`` and ``max_step``; a step
with no a priori enclosure is halved. The run stops, ``not certified``, when the enclosure
grows wider than ``max_width`` (next to a barrier blow-up it does), when no step of
``min_step`` has an a priori enclosure (the field is undefined on any box that reaches the
barrier), at the horizon, or when ``budget`` seconds are spent.

The enclosed system is ``controller/``'s code on real numbers: its state- and
time-dependent operations in ball arithmetic, the constants it combines them with (products
of the scenario's parameters) as the doubles it forms, a few units of the last place of
those products away from the exact ones.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from controller import Scenario, evaluate, vector_field
from controller.designs import design_of
from controller.robot import solve2
from verification.rechecks._tape import Kink, Tape, union

Array = NDArray[np.float64]

#: The seconds one certification may take (the budget the issue sets on a 2-core machine).
CERTIFY_BUDGET = 60.0
#: The width a step's remainder may add to the enclosure, per state component.
CERTIFY_TOLERANCE = 1e-9
#: The enclosure's largest diameter (rad, rad/s, kg) past which nothing is certified.
CERTIFY_MAX_WIDTH = 1.0
#: The Taylor order of a step where the field is smooth on the step's box.
CERTIFY_ORDER = 10
#: Bits of the balls' midpoints.
CERTIFY_PRECISION = 64
#: The longest and shortest step, in s.
CERTIFY_MAX_STEP, CERTIFY_MIN_STEP = 2e-2, 1e-9
#: The properties whose violation :func:`certify` encloses: the trace properties of a run.
CERTIFIABLE = ("barrier", "constraint", "region", "bounded", "lyapunov")


@dataclass(frozen=True)
class Tube:
    """The enclosure a certification computed: boxes at the step ends and over each step.

    ``lower``, ``upper`` have shape ``(n + 1, 6)`` at the times ``t``; ``step_lower``,
    ``step_upper`` shape ``(n, 6)``, holding the solution on ``[t[k], t[k + 1]]``.
    """

    t: Array
    lower: Array
    upper: Array
    step_lower: Array
    step_upper: Array


@dataclass(frozen=True)
class Certification:
    """A validated integration of a counterexample's run, and what it showed.

    ``status`` is ``certified`` (the property's margin, enclosed, lies below zero at ``time``:
    the true solution violates it) or ``not certified`` (``detail`` says why: the enclosure
    grew too wide, the budget ran out, the horizon was reached). ``margin`` is the enclosure
    ``(lower, upper)`` of the margin at ``time``, in the property's unit; ``width`` the
    largest diameter of the state's enclosure there; ``time`` the certifying time or the
    time reached.
    """

    name: str
    status: str
    detail: str
    margin: tuple[float, float]
    time: float
    width: float
    steps: int
    seconds: float
    method: str
    tube: Tube | None = field(default=None, repr=False, compare=False)

    @property
    def certified(self) -> bool:
        """Whether the violation is certain."""
        return self.status == "certified"


def _signals(scenario: Scenario, v: list[Any]) -> Any:
    y = np.array(v[1:], dtype=object)
    return evaluate(scenario, v[0], y[0:2], y[2:4], y[4:6])


def _energy(scenario: Scenario, v: list[Any]) -> list[Any]:
    """``V1``, the kinetic part and the adaptive part of ``V2``, and ``V2``."""
    signals = _signals(scenario, v)
    theta = scenario.robot.theta
    tilde = np.array(v[5:7], dtype=object) - theta
    adaptive = 0.5 * np.sum(tilde**2 / np.asarray(scenario.gains.Gamma))
    return [signals.V1, signals.V2 - signals.V1 - adaptive, adaptive, signals.V2]


def _dissipation(scenario: Scenario, v: list[Any]) -> list[Any]:
    """``rho + v^T Kv v`` of (32), ``rho`` the design's."""
    signals = _signals(scenario, v)
    kz, kv = np.asarray(scenario.gains.Kz), np.asarray(scenario.gains.Kv)
    rho = np.sum(design_of(scenario).dissipation(signals.xi, kz))
    return [rho + np.sum(kv * signals.v**2)]


#: Each certifiable property's margin (in its unit, negative where violated) as a function of
#: ``[t, state]``, or the signals its margin is formed from.
_MARGINS: dict[str, Callable[[Scenario, list[Any]], list[Any]]] = {
    "barrier": lambda s, v: [np.min(1.0 - np.abs(_signals(s, v).xi))],
    "constraint": lambda s, v: [np.min((lambda g: g.kc - np.abs(g.x))(_signals(s, v)))],
    "region": lambda s, v: [s.constraint.region_margin(_signals(s, v).x, v[0])],
    "bounded": _energy,
    "lyapunov": _energy,
}


def _rad(x: Any) -> float:
    return float(x.rad()) if x.is_finite() else math.inf


def _finite(balls: Sequence[Any]) -> bool:
    return all(b.is_finite() for b in balls)


class _Margin:
    """A property's margin along the enclosure, as balls, from the exact start on.

    For ``bounded``, ``1 - max(V1, kinetic, adaptive) / V2(0)``. For ``lyapunov``, (32) as
    ``W = V2 + int_0^t (rho + v^T Kv v)`` non-increasing: ``(W(t_i) - W(t_k)) / V2(0)`` for
    the earlier step end ``t_i`` of the least upper bound (``int`` summed from each step's
    ``h`` times the dissipation's enclosure on its box).
    """

    def __init__(self, scenario: Scenario, name: str, start: list[Any]) -> None:
        import flint

        self._name, self._arb = name, flint.arb
        self._tape = Tape(lambda v: _MARGINS[name](scenario, v), 7)
        self._v2 = union(self._tape.values(start))[3] if name in ("bounded", "lyapunov") else None
        self._dissipation = (
            Tape(lambda v: _dissipation(scenario, v), 7) if name == "lyapunov" else None
        )
        self._integral = flint.arb(0)
        self._least: Any = None

    def at(self, point: list[Any], step: list[Any] | None, h: Any) -> Any:
        """The margin at ``point`` (``[t, state]``); ``step`` is the box of the step before."""
        values = union(self._tape.values(point))
        if self._v2 is None:
            return values[0]
        if self._name == "bounded":
            largest = values[0].max(values[1]).max(values[2])
            return 1 - largest / self._v2
        if step is not None and self._dissipation is not None:
            d = union(self._dissipation.values(step))[0]
            self._integral += h * d
        w = values[3] + self._integral
        least = self._least
        if least is None or w.upper() < least.upper():
            self._least = w
        return self._arb(0) if least is None else (least - w) / self._v2


def _initial(scenario: Scenario) -> list[Any]:
    """The exact initial state's balls: joint angles by ``controller/``'s inverse kinematics.

    From the task-space position, velocity and estimates the scenario gives (doubles, exact).
    """
    import flint

    robot, elbow = scenario.robot, scenario.elbow

    def state(v: list[Any]) -> list[Any]:
        x = np.array(v[0:2], dtype=object)
        q = robot.inverse_kinematics(x, elbow)
        qdot = solve2(robot.jacobian(q), np.array(v[2:4], dtype=object))
        return [*q, *qdot]

    given = (*scenario.initial_position, *scenario.initial_velocity)
    joint = union(Tape(state, 4).values([flint.arb(float(g)) for g in given]))
    return [*joint, *(flint.arb(float(e)) for e in scenario.theta_hat0)]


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

    def __init__(self, field: Tape, order: int, tolerance: float, min_step: float) -> None:
        import flint

        self._field, self._order = field, order
        self._tolerance, self._min_step = tolerance, min_step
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
                return image
            guess = [_inflated(i.union(g), 0.5) for i, g in zip(image, guess, strict=True)]
        return None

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
        while True:
            t1 = s.t + h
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
            if excess > 8.0 * self._tolerance and h > 2.0 * self._min_step:
                h *= max(0.2, 0.9 * (self._tolerance / excess) ** (1 / (order + 1)))
                continue
            break
        flow = self._flow(length, jacobian)
        moved = flow * flint.arb_mat(s.A.tolist())
        middle = np.array([[float(moved[i, k].mid()) for k in range(6)] for i in range(6)])
        spread = np.linalg.norm(middle, axis=0) * np.array([_rad(r) for r in s.R])
        q, _ = np.linalg.qr(middle[:, np.argsort(-spread, kind="stable")])
        inverse = flint.arb_mat(q.tolist()).inv()
        c = np.array([float(v.mid()) for v in u])
        rest = flint.arb_mat([[v - float(m)] for v, m in zip(u, c, strict=True)])
        r = (inverse * moved) * flint.arb_mat([[v] for v in s.R]) + inverse * rest
        grown = 0.9 * (self._tolerance / max(excess, 1e-300)) ** (1 / (order + 1))
        method = "Taylor" if order > 1 else "order 2 across a kink"
        out = _Set(t1, c, q, [r[i, 0] for i in range(6)])
        return out, step, h * min(2.0, max(0.5, grown)), method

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
        jacobian = [union([[g[i][k] for k in range(1, 7)] for _, g in jets]) for i in range(6)]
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
                [sum((g[i][k + 1] * f[k] for k in range(6)), g[i][0]) for i in range(6)]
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

    def _flow(self, length: Any, jacobian: list[list[Any]]) -> Any:
        """Every matrix the flow's linearisation over the step can be: ``I + h [J] W``.

        ``W = I + [-d, d]`` entrywise with ``d = exp(h ||[J]||) - 1`` holds it over the step
        (Gronwall's bound on ``Phi' = M Phi``, ``M`` in ``[J]``).
        """
        flint = self._flint
        norm = max(sum(float(abs(v).upper()) for v in row) for row in jacobian)
        spread = float((length * norm).exp().upper()) - 1.0
        w = flint.arb_mat(
            [[int(i == k) + flint.arb(0, spread) for k in range(6)] for i in range(6)]
        )
        return _identity(flint) + flint.arb_mat(jacobian) * w * length


def _identity(flint: Any) -> Any:
    return flint.arb_mat([[int(i == k) for k in range(6)] for i in range(6)])


def _width(box: Sequence[Any]) -> float:
    return max(2.0 * _rad(b) for b in box)


@dataclass(frozen=True)
class _Settings:
    until: float
    order: int
    tolerance: float
    max_width: float
    budget: float
    max_step: float
    min_step: float
    keep_tube: bool


def certify(
    scenario: Scenario,
    name: str,
    *,
    until: float | None = None,
    order: int = CERTIFY_ORDER,
    tolerance: float = CERTIFY_TOLERANCE,
    max_width: float = CERTIFY_MAX_WIDTH,
    budget: float = CERTIFY_BUDGET,
    precision: int = CERTIFY_PRECISION,
    max_step: float = CERTIFY_MAX_STEP,
    min_step: float = CERTIFY_MIN_STEP,
    keep_tube: bool = False,
) -> Certification:
    """Enclose the run of ``scenario`` until property ``name`` is violated for certain.

    Parameters
    ----------
    scenario
        The counterexample's scenario; its initial state is taken exactly.
    name
        A property of :data:`CERTIFIABLE`; any other is ``not certified``, saying why.
    until
        The last time to integrate to; the scenario's horizon by default.
    order
        The Taylor order of the centre's steps where the field is smooth.
    tolerance, max_width, max_step, min_step
        The width a step's remainder may add, the enclosure's largest diameter, and the
        longest and shortest step (see the module docstring).
    budget
        Seconds of wall time before giving up.
    precision
        Bits of the balls' midpoints.
    keep_tube
        Keep the enclosure itself, as :attr:`Certification.tube`.

    Returns
    -------
    Certification
        ``certified`` at the first step end whose enclosed margin lies below zero, or ``not
        certified`` with the reason.
    """
    import flint

    method = (
        f"Lohner with QR, Taylor order {order} (2 across kinks), on Arb balls of "
        f"{precision} bits: controller/'s field, tolerance {tolerance:g}"
    )
    if name not in CERTIFIABLE:
        reason = f"{name} is not a property of one run that this method encloses"
        nothing = (math.nan, math.nan)
        return Certification(name, "not certified", reason, nothing, 0.0, 0.0, 0, 0.0, method)
    end = scenario.horizon if until is None else until
    settings = _Settings(end, order, tolerance, max_width, budget, max_step, min_step, keep_tube)
    before = flint.ctx.prec
    flint.ctx.prec = precision
    try:
        return _run(scenario, name, settings, method)
    finally:
        flint.ctx.prec = before


def _run(scenario: Scenario, name: str, settings: _Settings, method: str) -> Certification:
    import flint

    arb = flint.arb
    started = time.perf_counter()
    field_tape = Tape(
        lambda v: list(vector_field(scenario, v[0], np.array(v[1:], dtype=object))), 7
    )
    start = _initial(scenario)
    c = np.array([float(v.mid()) for v in start])
    s = _Set(0.0, c, np.eye(6), [v - float(m) for v, m in zip(start, c, strict=True)])
    watch = _Margin(scenario, name, [arb(0.0), *start])
    lohner = _Lohner(field_tape, settings.order, settings.tolerance, settings.min_step)
    margin = watch.at([arb(0.0), *start], None, None)
    tube: list[tuple[float, list[Any], list[Any] | None]] = [(0.0, start, None)]
    kinds: dict[str, int] = {}
    h, box = settings.max_step * 1e-2, start

    def result(status: str, why: str) -> Certification:
        kept = _tube(tube) if settings.keep_tube else None
        finite = margin.is_finite()
        bounds = (float(margin.lower()), float(margin.upper())) if finite else (-math.inf, math.inf)
        steps = ", ".join(f"{n} {kind}" for kind, n in kinds.items()) or "no step"
        detail = f"{why} ({steps})"
        seconds = time.perf_counter() - started
        count = sum(kinds.values())
        return Certification(
            name, status, detail, bounds, s.t, _width(box), count, seconds, method, kept
        )

    while True:
        width, shown = _width(box), margin.str(4, radius=True)
        if margin < 0:
            return result("certified", f"the enclosed margin {shown} < 0 at t = {s.t:.6g} s")
        if width > settings.max_width:
            return result(
                "not certified",
                f"the enclosure widened to {width:.3g} at t = {s.t:.6g} s before the margin "
                f"was decided: {shown}",
            )
        if time.perf_counter() - started > settings.budget:
            return result(
                "not certified",
                f"budget: {settings.budget:g} s spent at t = {s.t:.6g} s, width {width:.3g}, "
                f"margin {shown}",
            )
        if s.t >= settings.until:
            return result(
                "not certified",
                f"the margin's enclosure never lay below zero up to t = {s.t:.6g} s (last {shown})",
            )
        taken = lohner.step(s, min(h, settings.max_step, settings.until - s.t))
        if isinstance(taken, str):
            return result("not certified", f"{taken}, width {width:.3g}, margin {shown}")
        previous = arb(s.t)
        s, step, h, kind = taken
        kinds[kind] = kinds.get(kind, 0) + 1
        box = s.hull()
        length, span = arb(s.t) - previous, previous.union(arb(s.t))
        margin = watch.at([arb(s.t), *box], [span, *step], length)
        if settings.keep_tube:
            tube.append((s.t, box, step))


def _tube(tube: list[tuple[float, list[Any], list[Any] | None]]) -> Tube:
    def bounds(boxes: list[list[Any]]) -> tuple[Array, Array]:
        lower = np.array([[float(b.lower()) for b in box] for box in boxes]).reshape(-1, 6)
        upper = np.array([[float(b.upper()) for b in box] for box in boxes]).reshape(-1, 6)
        return lower, upper

    lower, upper = bounds([box for _, box, _ in tube])
    step_lower, step_upper = bounds([step for _, _, step in tube[1:] if step is not None])
    return Tube(np.array([t for t, _, _ in tube]), lower, upper, step_lower, step_upper)
