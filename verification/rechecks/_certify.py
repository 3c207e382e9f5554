"""Is a violation certain? Enclose the closed loop's solution until it shows one.

:func:`certify` integrates ``controller/``'s closed loop (:func:`controller.vector_field`,
recorded on a :class:`~verification.rechecks._tape.Tape`) from a counterexample's exact
initial state with the validated integrator of :mod:`~verification.rechecks._validated`, until
the enclosure of the property's margin lies below zero: the true solution of the equations
violates the property then, whatever the rounding and truncation errors. Derivation:
``docs/explanation/certification.md``.

The enclosed system is ``controller/``'s code on real numbers: its state- and time-dependent
operations in ball arithmetic, the constants it combines them with (products of the
scenario's parameters) as the doubles it forms.
"""

from __future__ import annotations

import dataclasses
import json
import math
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from controller import Scenario, evaluate, vector_field
from controller.designs import Design, design_of
from controller.robot import solve2
from verification.files import write_atomic
from verification.rechecks._replay import load
from verification.rechecks._tape import Tape, union
from verification.rechecks._validated import (
    ENCLOSE_MAX_STEP,
    ENCLOSE_MIN_STEP,
    ENCLOSE_ORDER,
    ENCLOSE_PRECISION,
    ENCLOSE_RELATIVE,
    ENCLOSE_TOLERANCE,
    Step,
    march,
    width,
)

#: The seconds one certification may take: the budget set for a 2-core machine.
CERTIFY_BUDGET = 60.0
#: The enclosure's largest diameter (rad, rad/s, kg) past which nothing is certified: a
#: width of 1e-2 rad moves the hand by 3e-3 m at the arm's 0.3 m links, more than the
#: committed counterexamples' margins, so a wider enclosure cannot decide one.
CERTIFY_MAX_WIDTH = 1e-2
#: The properties whose violation :func:`certify` encloses: the properties of one run whose
#: margin is a function of the state (and, for ``lyapunov``, of its integral).
CERTIFIABLE = ("barrier", "constraint", "region", "bounded", "lyapunov")
#: Kinds of violation (``verification.rechecks.KINDS``) that are the end of the run: the
#: barrier, where the closed loop's field is undefined, or a blow-up, where the enclosure's
#: width grows with the signals; a validated integration, which bounds the field over each
#: step, cannot reach either (docs/explanation/certification.md).
AT_THE_BARRIER = ("reaches the barrier", "finite-time blow-up")
#: The outcomes of a certification.
CERTIFICATE_OUTCOMES = ("certified", "not certified")
#: The half-width of the ball about ``xi = 0`` on which a design's ``E'`` must have a
#: derivative (:func:`field_jump`): any ball about 0 shows continuity there; 2^-20 keeps it
#: inside every design's smooth part near 0 (the log barrier's ``E''`` changes by 2^-40 on it).
CONTINUITY_BALL = 2.0**-20


@dataclass(frozen=True)
class Certificate:
    """A validated integration of a counterexample's run, and what it showed.

    ``name`` is the property's. ``outcome`` is ``certified`` (the property's margin,
    enclosed, lies below zero at ``time``: the exact solution violates it) or ``not
    certified`` (``reason`` says why). ``margin`` is the enclosure ``(lower, upper)`` of the
    margin at ``time``, in the property's unit (``nan`` where nothing was integrated, ``null``
    in JSON); ``width`` the largest diameter of the state's enclosure there; ``time`` the
    certifying time, or the time reached.
    """

    name: str
    outcome: str
    reason: str
    time: float
    margin: tuple[float, float]
    width: float
    steps: int
    seconds: float
    method: str

    @property
    def certified(self) -> bool:
        """Whether the violation is certain."""
        return self.outcome == "certified"

    def to_json(self) -> dict[str, Any]:
        """The certificate as the counterexample file's ``certificate`` entry."""
        out = dataclasses.asdict(self)
        if any(math.isnan(m) for m in self.margin):
            out["margin"] = None
        return out

    @classmethod
    def from_json(cls, entry: object) -> Certificate:
        """A counterexample file's ``certificate`` entry, checked field by field.

        Raises
        ------
        ValueError
            Naming the field that is missing or of the wrong kind.
        """
        if not isinstance(entry, dict):
            raise ValueError(f"a certificate must be a JSON object, got {entry!r}")
        text, number = ("name", "outcome", "reason", "method"), ("time", "width", "seconds")
        kinds: dict[str, Any] = {**dict.fromkeys(text, str), **dict.fromkeys(number, float)}
        kinds["steps"] = int
        for key, kind in kinds.items():
            value = entry.get(key)
            if not isinstance(value, kind) and not (kind is float and isinstance(value, int)):
                raise ValueError(
                    f"a certificate's {key!r} must be a {kind.__name__}, got {value!r}"
                )
        if entry["outcome"] not in CERTIFICATE_OUTCOMES:
            raise ValueError(f"a certificate's 'outcome' must be one of {CERTIFICATE_OUTCOMES}")
        margin = entry.get("margin")
        if margin is None:
            margin = (math.nan, math.nan)
        if not (isinstance(margin, list | tuple) and len(margin) == 2):
            raise ValueError(
                f"a certificate's 'margin' must be [lower, upper] or null, got {margin!r}"
            )
        return cls(
            entry["name"], entry["outcome"], entry["reason"], float(entry["time"]),
            (float(margin[0]), float(margin[1])), float(entry["width"]), entry["steps"],
            float(entry["seconds"]), entry["method"],
        )  # fmt: skip


def _signals(scenario: Scenario, v: list[Any]) -> Any:
    y = np.array(v[1:], dtype=object)
    return evaluate(scenario, v[0], y[0:2], y[2:4], y[4:6])


def _energy(scenario: Scenario, v: list[Any]) -> list[Any]:
    """``V1``, the kinetic part and the adaptive part of ``V2``, and ``V2``."""
    signals = _signals(scenario, v)
    tilde = np.array(v[5:7], dtype=object) - scenario.robot.theta
    adaptive = 0.5 * np.sum(tilde**2 / np.asarray(scenario.gains.Gamma))
    return [signals.V1, signals.V2 - signals.V1 - adaptive, adaptive, signals.V2]


def _dissipation(scenario: Scenario, v: list[Any]) -> list[Any]:
    """``rho + v^T Kv v`` of (32), ``rho`` the design's."""
    signals = _signals(scenario, v)
    kz, kv = np.asarray(scenario.gains.Kz), np.asarray(scenario.gains.Kv)
    rho = np.sum(design_of(scenario).dissipation(signals.xi, kz))
    return [rho + np.sum(kv * signals.v**2)]


def _constraint(scenario: Scenario, v: list[Any]) -> list[Any]:
    signals = _signals(scenario, v)
    return [np.min(signals.kc - np.abs(signals.x))]


#: Each certifiable property's margin (in its unit, negative where violated) as a function of
#: ``[t, state]``, or the signals its margin is formed from (see :class:`_Margin`).
_MARGINS: dict[str, Callable[[Scenario, list[Any]], list[Any]]] = {
    "barrier": lambda s, v: [np.min(1.0 - np.abs(_signals(s, v).xi))],
    "constraint": _constraint,
    "region": lambda s, v: [s.constraint.region_margin(_signals(s, v).x, v[0])],
    "bounded": _energy,
    "lyapunov": _energy,
}


class _Margin:
    """A property's margin along the enclosure, as balls, from the exact start on.

    For ``bounded``, ``1 - max(V1, kinetic, adaptive) / V2(0)``. For ``lyapunov``, (32) as
    ``W = V2 + int_0^t (rho + v^T Kv v)`` non-increasing: ``(W(t_i) - W(t_k)) / V2(0)`` for
    the earlier step end ``t_i`` of the least upper bound (the integral summed from each
    step's ``h`` times the dissipation's enclosure on its box).
    """

    def __init__(self, scenario: Scenario, name: str, start: list[Any]) -> None:
        import flint

        self._name, self._arb = name, flint.arb
        self._tape = Tape(lambda v: _MARGINS[name](scenario, v), 7)
        energy = name in ("bounded", "lyapunov")
        self._v2 = union(self._tape.values(start))[3] if energy else None
        self._dissipation = (
            Tape(lambda v: _dissipation(scenario, v), 7) if name == "lyapunov" else None
        )
        self._integral = flint.arb(0)
        self._least: Any = None

    def at(self, point: list[Any], over: list[Any] | None, h: Any) -> Any:
        """The margin at ``point`` (``[t, state]``); ``over`` is the box of the step before."""
        values = union(self._tape.values(point))
        if self._v2 is None:
            return values[0]
        if self._name == "bounded":
            return 1 - values[0].max(values[1]).max(values[2]) / self._v2
        if over is not None and self._dissipation is not None:
            self._integral += h * union(self._dissipation.values(over))[0]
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


def certify_run(
    scenario: Scenario,
    name: str,
    *,
    until: float | None = None,
    budget: float = CERTIFY_BUDGET,
    max_width: float = CERTIFY_MAX_WIDTH,
    tolerance: float = ENCLOSE_TOLERANCE,
    relative: float = ENCLOSE_RELATIVE,
    order: int = ENCLOSE_ORDER,
    precision: int = ENCLOSE_PRECISION,
    max_step: float = ENCLOSE_MAX_STEP,
    min_step: float = ENCLOSE_MIN_STEP,
) -> Certificate:
    """Enclose the run of ``scenario`` until property ``name`` is violated for certain.

    Parameters
    ----------
    scenario
        The counterexample's scenario; its initial state is taken exactly.
    name
        A property of :data:`CERTIFIABLE`; any other is ``not certified``, saying why.
    until
        The last time to integrate to; the scenario's horizon by default.
    budget
        Seconds of wall time before giving up.
    max_width
        The enclosure's largest diameter past which nothing is decided.
    tolerance, relative, order, precision, max_step, min_step
        The validated integrator's (:func:`~verification.rechecks.enclose`).

    Returns
    -------
    Certificate
        ``certified`` at the first step end whose enclosed margin lies below zero, or ``not
        certified`` with the reason.

    Raises
    ------
    ValueError
        For a negative or infinite ``until``, or a ``budget`` or ``max_width`` that is not
        positive.
    """
    import flint

    method = (
        f"Lohner with QR, Taylor order {order} (2 across kinks), Arb balls of {precision} "
        f"bits, on controller.vector_field; tolerance {tolerance:g} per step, or {relative:g} "
        "of the set's width"
    )
    if name not in CERTIFIABLE:
        return _not_enclosed(name, _not_certifiable(name), method)
    end = scenario.horizon if until is None else until
    if not (0 <= end < math.inf and budget > 0 and max_width > 0):
        raise ValueError(
            f"certify needs 0 <= until < inf, budget > 0 and max_width > 0, got until = {end!r}, "
            f"budget = {budget!r}, max_width = {max_width!r}"
        )
    jump = field_jump(design_of(scenario))
    if jump:
        return _not_enclosed(name, jump, method)
    before = flint.ctx.prec
    flint.ctx.prec = precision
    try:
        started = time.perf_counter()
        field = Tape(lambda v: list(vector_field(scenario, v[0], np.array(v[1:], dtype=object))), 7)
        start = _initial(scenario)
        steps = march(field, start, end, order=order, tolerance=tolerance, relative=relative,
                      max_step=max_step, min_step=min_step)  # fmt: skip
        return _watch(scenario, name, start, steps, budget, max_width, started, method)
    finally:
        flint.ctx.prec = before


def field_jump(design: Design) -> str:
    """Why the closed loop's field may jump where ``z_i = 0`` under ``design``; ``""`` if not.

    The validated integrator needs a continuous field (its mean-value form bounds the
    difference of two solutions by the branches' Jacobians, which a jump escapes). The
    coupling ``g = -E'(xi) / k`` switches ``k`` where ``z_i = 0``, so it is continuous there
    when ``E'(0) = 0`` and ``E'`` is continuous at 0: shown by ``E'`` of the exact 0, a ball
    that is exactly 0, and ``E'`` with its derivative, both finite, on a ball about 0 (jets of
    :mod:`verification.proofs`; a branch the ball does not decide shows nothing). ``alpha``
    is C¹ there (step (20), proved) and the torque's cut is continuous.
    """
    import flint

    from verification.proofs import Jet, Undecided, leaf, objects, precision

    where = f"design {design.name!r}"
    with precision(64):
        try:
            at_zero = leaf(design.shape_slope(objects([Jet(flint.arb(0))]))[0])
            near = design.shape_slope(objects(Jet.variables([flint.arb(0, CONTINUITY_BALL)])))[0]
        except (Undecided, ArithmeticError, AttributeError, TypeError, ValueError) as error:
            return (
                f"{where}: E' on a ball about 0 could not be evaluated as one smooth function "
                f"({type(error).__name__}: {error}), so the field may jump where z_i = 0; the "
                "enclosure's mean-value form does not hold across a jump"
            )
    if not (at_zero.is_exact() and at_zero == 0):
        return (
            f"{where}: E'(0) = {at_zero} is not 0, so the coupling g = -E'(0) / k jumps where "
            "z_i = 0 and k switches; the enclosure's mean-value form does not hold across a jump"
        )
    slope = near.slopes[0] if isinstance(near, Jet) and near.slopes else None
    if slope is None or not (leaf(near).is_finite() and leaf(slope).is_finite()):
        return (
            f"{where}: E' has no bounded derivative on a ball about 0, so it may jump where "
            "z_i = 0; the enclosure's mean-value form does not hold across a jump"
        )
    return ""


def _not_certifiable(name: str) -> str:
    """Why property ``name``, not one of :data:`CERTIFIABLE`, has no certificate."""
    from verification import catalog

    if name == "proof_steps":
        return (
            "proof_steps is a property of sampled states, not of one run, which this method "
            "does not enclose; without a torque limit the proofs decide its steps pointwise "
            "instead (verification.proofs.prove_step, claims eq-19 to eq-32)"
        )
    if name not in catalog.PROPERTIES:
        return (
            f"{name} is an STL requirement, whose robustness the harness judges on the accepted "
            "steps (discrete time); this method encloses the continuous solution, and no STL "
            "robustness"
        )
    return f"{name} is not a property of one run's state that this method encloses"


def _not_enclosed(name: str, reason: str, method: str) -> Certificate:
    """A certificate of what was not integrated at all, saying why."""
    return Certificate(name, "not certified", reason, 0.0, (math.nan, math.nan), 0.0, 0, 0.0,
                       method)  # fmt: skip


def _bounds(ball: Any) -> tuple[float, float]:
    """A ball's endpoints as doubles, each moved one ulp outward from the nearest."""
    if not ball.is_finite():
        return (-math.inf, math.inf)
    low, high = float(ball.lower()), float(ball.upper())
    return (float(np.nextafter(low, -np.inf)), float(np.nextafter(high, np.inf)))


def _watch(
    scenario: Scenario,
    name: str,
    start: list[Any],
    steps: Iterable[Step | str],
    budget: float,
    max_width: float,
    started: float,
    method: str,
) -> Certificate:
    """Follow the margin along ``steps`` until it is decided, widens, or time runs out."""
    import flint

    arb = flint.arb
    watch = _Margin(scenario, name, [arb(0.0), *start])
    margin, t, box, count = watch.at([arb(0.0), *start], None, None), 0.0, start, 0
    kinds: dict[str, int] = {}

    def result(outcome: str, why: str) -> Certificate:
        bounds = _bounds(margin)
        taken = ", ".join(f"{n} {kind}" for kind, n in kinds.items()) or "no step"
        seconds = time.perf_counter() - started
        return Certificate(name, outcome, f"{why} ({taken})", t, bounds, width(box), count,
                           seconds, method)  # fmt: skip

    iterator = iter(steps)
    while True:
        wide, shown = width(box), "[{:.4g}, {:.4g}]".format(*_bounds(margin))
        if margin < 0:
            return result("certified", f"the enclosed margin {shown} < 0 at t = {t:.6g} s")
        if wide > max_width:
            return result(
                "not certified",
                f"the enclosure widened to {wide:.3g} at t = {t:.6g} s before the margin was "
                f"decided: {shown}",
            )
        if time.perf_counter() - started > budget:
            return result(
                "not certified",
                f"budget: {budget:g} s spent at t = {t:.6g} s, width {wide:.3g}, margin {shown}",
            )
        item = next(iterator, None)
        if item is None:
            return result(
                "not certified",
                f"the enclosed margin never lay below zero up to t = {t:.6g} s (last {shown})",
            )
        if isinstance(item, str):
            return result("not certified", f"{item}, width {wide:.3g}, margin {shown}")
        kinds[item.method] = kinds.get(item.method, 0) + 1
        length, span = arb(item.t) - arb(t), arb(t).union(arb(item.t))
        t, box, count = item.t, item.box, count + 1
        margin = watch.at([arb(t), *box], [span, *item.over], length)


def certify(
    path: Path | str,
    *,
    budget: float = CERTIFY_BUDGET,
    max_width: float = CERTIFY_MAX_WIDTH,
    tolerance: float = ENCLOSE_TOLERANCE,
) -> Certificate:
    """Certify the counterexample in the JSON file ``path`` (what ``check`` writes).

    The run is enclosed from the file's exact initial state until the violation is certain,
    or until the scenario's horizon (see :func:`certify_run`). A violation of a kind in
    :data:`AT_THE_BARRIER` is not integrated: it is ``not certified``, saying why.

    Raises
    ------
    CounterexampleError
        For a file :func:`~verification.rechecks.load` refuses.
    """
    record, scenario, _ = load(Path(path))
    if record.get("kind") in AT_THE_BARRIER:
        reason = (
            f"{record['kind']}: the run ends where its signals grow without bound, at the "
            "barrier where the field ends or in a divergence; no enclosure follows it there, so "
            "it stays confirmed"
        )
        return _not_enclosed(record["property"], reason, "none: not integrated")
    return certify_run(scenario, record["property"], budget=budget, max_width=max_width,
                       tolerance=tolerance)  # fmt: skip


def certify_all(
    source: Path | str | Iterable[Path | str], *, budget: float = CERTIFY_BUDGET
) -> dict[Path, Certificate]:
    """Certify each counterexample of a campaign cell's folder, or of a list of JSON paths.

    A folder's counterexamples are its ``*.json`` files but ``summary.json``; each is
    certified in turn, with ``budget`` seconds of its own.

    Raises
    ------
    CounterexampleError
        For a file :func:`~verification.rechecks.load` refuses.
    """
    if isinstance(source, str | Path) and Path(source).is_dir():
        paths = sorted(p for p in Path(source).glob("*.json") if p.name != "summary.json")
    elif isinstance(source, str | Path):
        paths = [Path(source)]
    else:
        paths = [Path(p) for p in source]
    return {path: certify(path, budget=budget) for path in paths}


def write_certificate(path: Path, certificate: Certificate) -> None:
    """Write ``certificate`` into the counterexample JSON ``path``, atomically."""
    written = json.loads(path.read_text(encoding="utf-8"))
    written["certificate"] = certificate.to_json()
    write_atomic(path, (json.dumps(written, indent=2, allow_nan=True) + "\n").encode())
