"""The i.i.d. phase: scenarios drawn independently from a stated distribution, and a bound.

The targeted search (:mod:`verification.search._check`) is what finds counterexamples: Hypothesis
steers toward small margins and shrinks. It says nothing about how likely a violation is. This
phase does: ``N`` scenarios are drawn independently from :data:`DISTRIBUTION`, simulated on the
fast path and judged by every trace property; for ``k`` violations among the ``n`` judged the
exact Clopper-Pearson one-sided 95 % upper bound on the violation probability *under that
distribution* is reported (:func:`clopper_pearson_upper`).

The distribution covers the scenario space of :mod:`verification.scenarios._space`, which the
strategies of the searches read too (the same ranges and the same construction, drawn with numpy's
``Generator`` instead of Hypothesis), around a base scenario:

- each ``just(paper value) | varied values`` choice of the strategies keeps the base's value
  with probability ``keep`` (0.5) and otherwise draws the varied value;
- sizes, fractions, phases, rates and velocities are uniform on the strategies' ranges; gains,
  which span decades, are log-uniform on theirs;
- discrete choices (constraint shape, reference shape, ``theta_hat(0)`` near or far from the
  masses, elbow branch, an initial position at the edge or anywhere) are uniform over the
  options, with the probabilities stated in :data:`DISTRIBUTION`.

:class:`controller.Scenario` refuses a draw that breaks Assumptions 1-3 or (33). Such a draw is
redrawn, and the refusals are counted and reported with the acceptance rate: the distribution
the bound is about is the **conditional** one, the proposal above given that the scenario is
valid. Nothing is dropped silently.

The state properties (``alpha_c1``, ``proof_steps``) judge the vector field at sampled states,
not a run. For them each accepted scenario also gets one state, drawn from
:data:`STATE_DISTRIBUTION` on a stream of its own (so the scenarios are the same with or
without them): the same bands as :func:`verification.scenarios.sampled_states`, which put
``xi_i`` near 0, at 0 and near the barrier as often as anywhere, since that is where the
proof's inequalities are tight. Their bound is about a (scenario, state) pair drawn so.

An example the property cannot judge (``inconclusive``: the run ended early for a reason that
says nothing about it, or ``region`` from a start outside the stated region; ``not testable``:
``convergence``) is counted apart and left out of ``n``: the bound is about the judged ones.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from scipy import special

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
    ScenarioError,
    StaticBox,
)
from controller.designs import Parts, design_of
from verification import catalog, properties
from verification.properties import Verdict, stl
from verification.rechecks import Audit, judged_run, judged_states
from verification.scenarios import (
    COS_LIMIT,
    TORQUE_LIMIT,
    SampledStates,
    fits,
    reachable,
    reference_room,
    states_from_units,
    xi_fraction,
)
from verification.scenarios import DISTRIBUTION as DISTRIBUTION
from verification.scenarios import STATE_DISTRIBUTION as STATE_DISTRIBUTION

#: Confidence of the one-sided upper bound.
CONFIDENCE = 0.95

#: Most redraws of one scenario before the phase gives up (a base whose neighbourhood is
#: almost all invalid is a defect of the sampler, not something to wait out).
MAX_REDRAWS = 1000


def clopper_pearson_upper(violations: int, n: int, confidence: float = CONFIDENCE) -> float:
    """The exact one-sided Clopper-Pearson upper bound on a probability from ``k`` of ``n``.

    The ``p`` at which ``P(X <= k) = 1 - confidence`` for ``X ~ Binomial(n, p)``, i.e. the
    ``confidence`` quantile of ``Beta(k + 1, n - k)``; for ``k = 0`` it is
    ``1 - (1 - confidence)^(1/n)``, for ``k = n`` it is 1.

    Raises
    ------
    ValueError
        If ``n < 1``, ``k`` is not in ``[0, n]`` or ``confidence`` not in ``(0, 1)``.
    """
    if n < 1 or not 0 <= violations <= n:
        raise ValueError(f"need 0 <= violations <= n and n >= 1, got {violations} of {n}")
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence must be in (0, 1), got {confidence}")
    if violations == n:
        return 1.0
    return float(special.betaincinv(violations + 1, n - violations, confidence))


class _Sampler:
    """numpy draws by the specs of :data:`DISTRIBUTION`, each recorded under its name."""

    def __init__(self, rng: np.random.Generator) -> None:
        self.rng = rng
        self.drawn: dict[str, list[float]] = {}

    def note(self, name: str, value: float) -> float:
        self.drawn.setdefault(name, []).append(value)
        return value

    def number(self, name: str, spec: dict[str, Any], low: float = 0, high: float = 0) -> float:
        """A number by ``spec``; ``low``, ``high`` replace bounds the spec states as formulas."""
        a = spec["low"] if isinstance(spec["low"], int | float) else low
        b = spec["high"] if isinstance(spec["high"], int | float) else high
        if spec["law"] == "log-uniform":
            return self.note(name, float(math.exp(self.rng.uniform(math.log(a), math.log(b)))))
        excluded = float(spec.get("excluded", 0.0))
        while True:
            value = float(self.rng.uniform(a, b))
            if abs(value) > excluded or excluded == 0.0:
                return self.note(name, value)

    def pair(self, name: str, spec: dict[str, Any]) -> tuple[float, float]:
        return self.number(name, spec), self.number(name, spec)

    def choice(self, name: str, choices: dict[str, float]) -> str:
        options = list(choices)
        k = int(self.rng.choice(len(options), p=np.asarray(list(choices.values()))))
        self.note(name, float(k))
        return options[k]

    def keep(self, name: str, probability: float) -> bool:
        return bool(self.note(name, float(self.rng.random() < probability)))


def _constraint(draw: _Sampler, base: Constraint) -> Constraint:
    spec = DISTRIBUTION["constraint"]
    kind = draw.choice("constraint", spec["choices"])
    if kind == "base":
        return base
    size = spec["size"]
    if kind == "StaticBox":
        return StaticBox(draw.pair("constraint.size", size))
    if kind == "EllipseConstraint":
        return EllipseConstraint(draw.pair("constraint.size", size))
    mean = draw.pair("constraint.size", size)
    share = draw.pair("constraint.amplitude_fraction", spec["breathing_amplitude_fraction"])
    return BreathingBox(
        mean=mean,
        amplitude=(share[0] * mean[0], share[1] * mean[1]),
        rate=draw.pair("constraint.rate", spec["breathing_rate"]),
        phase=draw.pair("constraint.phase", spec["breathing_phase"]),
    )


def _reference(draw: _Sampler, constraint: Constraint, base: Reference) -> Reference:
    """As :func:`verification.scenarios.references`: strictly inside the region."""
    spec = DISTRIBUTION["reference"]
    r1, r2, ellipse = reference_room(constraint)
    if fits(base, r1, r2) and draw.keep("reference.keep", spec["keep"]):
        return base
    fill = draw.number("reference.fill", spec["fill"])
    if draw.choice("reference", spec["choices"]) == "Circle":
        room = min(r1, r2) * fill
        share = draw.number("reference.circle_share", spec["circle_share"])
        angle = draw.number("reference.phase", spec["phase"])
        offset = (1 - share) * room
        return Circle(
            radius=share * room,
            rate=draw.number("reference.rate", spec["rate"]),
            phase=draw.number("reference.phase", spec["phase"]),
            center=(offset * math.cos(angle), offset * math.sin(angle)),
        )
    scale = fill / math.sqrt(2) if ellipse else fill
    amplitude, center = [], []
    for r in (r1, r2):
        share = draw.number("reference.lissajous_share", spec["lissajous_share"])
        amplitude.append(share * r * scale)
        where = draw.number("reference.lissajous_center", spec["lissajous_center"])
        center.append(where * (1 - share) * r * scale)
    return Lissajous(
        amplitude=(amplitude[0], amplitude[1]),
        rate=(
            draw.number("reference.rate", spec["rate"]),
            draw.number("reference.rate", spec["rate"]),
        ),
        phase=(
            draw.number("reference.phase", spec["phase"]),
            draw.number("reference.phase", spec["phase"]),
        ),
        center=(center[0], center[1]),
    )


def _robot(draw: _Sampler, constraint: Constraint, base: Robot) -> Robot:
    """As :func:`verification.scenarios.robots`: a base from which the region is reachable."""
    spec = DISTRIBUTION["robot"]
    masses, lengths = spec["masses"], spec["lengths"]
    m1, m2 = (base.m1, base.m2)
    if not draw.keep("robot.masses.keep", masses["keep"]):
        m1, m2 = draw.pair("robot.masses", masses)
    l1, l2 = (base.l1, base.l2)
    if not draw.keep("robot.lengths.keep", lengths["keep"]):
        l1, l2 = draw.pair("robot.lengths", lengths)
    bound = constraint.bound()
    r_low = math.sqrt(max(l1**2 + l2**2 - 2 * l1 * l2 * COS_LIMIT, 0.0))
    r_high = math.sqrt(l1**2 + l2**2 + 2 * l1 * l2 * COS_LIMIT)
    kept = Robot(m1, m2, l1, l2, base.base)
    if reachable(kept, bound, r_low, r_high) and draw.keep("robot.base.keep", spec["base"]["keep"]):
        return kept
    bx = draw.number("robot.base_x_fraction", spec["base_x_fraction"]) * float(bound[0])
    d_high = math.sqrt(max(r_high**2 - (bound[0] + abs(bx)) ** 2, 0.0)) - 2 * bound[1]
    if d_high > 1.02 * r_low:
        d = draw.number("robot.base_depth", spec["base_depth"], 1.01 * r_low, 0.99 * d_high)
        return Robot(m1, m2, l1, l2, (bx, -(float(bound[1]) + d)))
    scale = max(1.0, 1.6 * float(np.max(bound)) / 0.15)
    return Robot(m1, m2, 0.3 * scale, 0.3 * scale, (0.0, -0.35 * scale))


def _position_fraction(draw: _Sampler) -> tuple[float, float] | None:
    """Fractions of the start box's half-widths, or ``None`` for the base's own start."""
    spec = DISTRIBUTION["initial_position"]
    if draw.choice("initial_position", spec["choices"]) == "origin":
        return None
    out = []
    for _ in range(2):
        if draw.choice("initial_position.axis", spec["per_axis"]["choices"]) == "edge":
            values = spec["edge"]["values"]
            magnitude = values[int(draw.rng.integers(len(values)))]
            out.append(draw.note("initial_position.edge", magnitude * draw.rng.choice((-1, 1))))
        else:
            out.append(draw.number("initial_position.anywhere", spec["anywhere"]))
    return out[0], out[1]


def _gains(draw: _Sampler, base: Gains) -> Gains:
    spec = DISTRIBUTION["gains"]
    values: dict[str, Any] = {}
    for name in ("lam", "Gamma", "Kv", "Kz"):
        if draw.keep(f"gains.{name}.keep", spec["keep"]):
            values[name] = getattr(base, name)
        elif name == "lam":
            values[name] = draw.number("gains.lam", spec[name])
        else:
            values[name] = draw.pair(f"gains.{name}", spec[name])
    return Gains(**values)


def propose(base: Scenario, law: str, draw: _Sampler) -> Scenario:
    """One draw of the proposal :data:`DISTRIBUTION` around ``base``, checked by ``Scenario``.

    Raises
    ------
    ScenarioError
        If the draw breaks an assumption (the caller redraws and counts it).
    """
    constraint = _constraint(draw, base.constraint)
    reference = _reference(draw, constraint, base.reference)
    robot = _robot(draw, constraint, base.robot)
    centre, half = design_of(base).start_box(Parts(constraint, reference, base.horizon))
    f = _position_fraction(draw)
    own = np.asarray(base.initial_position)
    if f is None:
        x0 = own if np.all(np.abs(own - centre) < half) else centre
    else:
        x0 = centre + np.asarray(f) * half
    velocity = base.initial_velocity
    spec = DISTRIBUTION["initial_velocity"]
    if not draw.keep("initial_velocity.keep", spec["keep"]):
        velocity = draw.pair("initial_velocity", spec)
    estimate = DISTRIBUTION["theta_hat0"]
    which = draw.choice("theta_hat0", estimate["choices"])
    theta_hat0 = base.theta_hat0
    if which != "base":
        k = draw.pair(f"theta_hat0.{which}", estimate[which])
        theta_hat0 = (k[0] * robot.theta[0], k[1] * robot.theta[1])
    flipped = draw.choice("elbow", DISTRIBUTION["elbow"]["choices"]) == "flipped"
    limit = base.torque_limit
    if limit is not None and not draw.keep("torque_limit.keep", TORQUE_LIMIT["keep"]):
        k = draw.pair("torque_limit", TORQUE_LIMIT)
        limit = (limit[0] * k[0], limit[1] * k[1])
    return Scenario(
        robot=robot,
        theta_hat0=(float(theta_hat0[0]), float(theta_hat0[1])),
        initial_position=(float(x0[0]), float(x0[1])),
        initial_velocity=(float(velocity[0]), float(velocity[1])),
        elbow=-base.elbow if flipped else base.elbow,
        constraint=constraint,
        reference=reference,
        gains=_gains(draw, base.gains),
        law=law,
        design=base.design,
        horizon=base.horizon,
        torque_limit=limit,
    )


def draw_scenarios(
    base: Scenario, law: str, n: int, seed: int
) -> tuple[list[Scenario], int, dict[str, list[float]]]:
    """``n`` valid scenarios drawn independently, the refusals on the way, and every raw draw.

    Raises
    ------
    RuntimeError
        If :data:`MAX_REDRAWS` draws in a row are refused.
    """
    draw = _Sampler(np.random.default_rng(seed))
    out: list[Scenario] = []
    refused = 0
    while len(out) < n:
        for _ in range(MAX_REDRAWS):
            try:
                out.append(propose(base, law, draw))
                break
            except ScenarioError:
                refused += 1
        else:
            raise RuntimeError(f"{MAX_REDRAWS} draws in a row were refused around {base}")
    return out, refused, draw.drawn


def _state(draw: _Sampler, scenario: Scenario) -> SampledStates:
    """One state for ``scenario`` by :data:`STATE_DISTRIBUTION`."""
    spec = STATE_DISTRIBUTION
    row = [draw.number("state.t", spec["t"])]
    for _ in range(2):
        band = draw.choice("state.xi_band", spec["xi_band"]["choices"])
        magnitude = draw.number("state.band_magnitude", spec["band_magnitude"])
        sign = draw.choice("state.band_sign", spec["band_sign"]["choices"])
        row.append(xi_fraction(band, magnitude, 1.0 if sign == "+" else -1.0))
    row.append(float(draw.keep("state.near_v", spec["near_v"]["probability"])))
    row += [*draw.pair("state.rate", spec["rate"]), *draw.pair("state.estimate", spec["estimate"])]
    return states_from_units(scenario, np.array([row]), properties.kernel_alpha)


def draw_states(
    scenarios: list[Scenario], seed: int
) -> tuple[list[SampledStates], dict[str, list[float]]]:
    """One state per scenario by :data:`STATE_DISTRIBUTION`, and every raw draw.

    The stream is spawned from ``seed`` apart from that of :func:`draw_scenarios`.
    """
    stream = np.random.SeedSequence(seed).spawn(1)[0]
    draw = _Sampler(np.random.default_rng(stream))
    return [_state(draw, scenario) for scenario in scenarios], draw.drawn


@dataclass(frozen=True)
class IidProperty:
    """One property over the i.i.d. draws: ``violations`` of ``n`` judged, and the bound.

    ``inconclusive`` counts the draws it could not judge (left out of ``n``), ``not_testable``
    those no finite run decides, ``not_applicable`` those whose design makes no such claim;
    ``upper_95`` is ``None`` when nothing was judged.
    """

    n: int
    violations: int
    inconclusive: int
    not_testable: int
    upper_95: float | None
    not_applicable: int = 0
    #: For ``proof_steps``: ``{"n", "violations", "upper_95"}`` of each step of the proof
    #: (``"(19)"``, ...) over the same judged draws, for a claim about one step.
    steps: dict[str, dict[str, Any]] | None = None

    def to_json(self) -> dict[str, Any]:
        """The figures as one JSON entry, with ``"steps"`` when it has them.

        The entry is ``{"n", "violations", "inconclusive", "not_testable", "not_applicable",
        "upper_95"}``, and ``"steps"`` when it has them.
        """
        out: dict[str, Any] = {
            "n": self.n,
            "violations": self.violations,
            "inconclusive": self.inconclusive,
            "not_testable": self.not_testable,
            "not_applicable": self.not_applicable,
            "upper_95": self.upper_95,
        }
        if self.steps is not None:
            out["steps"] = self.steps
        return out


@dataclass(frozen=True)
class IidResult:
    """What the i.i.d. phase found: per property figures, and the violating draws.

    ``violating`` maps a property to its violating ``(scenario, states, verdict)`` triples
    (``states`` ``None`` for a trace property), for the search to re-check; ``scenarios`` are
    all the accepted draws and ``states`` their states, if any (for coverage).
    """

    seed: int
    drawn: int
    refused: int
    seconds: float
    properties: dict[str, IidProperty]
    violating: dict[str, tuple[tuple[Scenario, SampledStates | None, Verdict], ...]] = field(
        repr=False
    )
    scenarios: tuple[Scenario, ...] = field(repr=False, default=())
    #: The state of each draw, when state properties were judged (for coverage).
    states: tuple[SampledStates, ...] = field(repr=False, default=())

    @property
    def acceptance(self) -> float:
        """Share of proposals ``Scenario`` accepted."""
        return self.drawn / (self.drawn + self.refused) if self.drawn else 0.0

    def to_json(self) -> dict[str, Any]:
        """The phase's description for ``summary.json``: distribution, acceptance, figures."""
        return {
            "seed": self.seed,
            "drawn": self.drawn,
            "refused": self.refused,
            "acceptance": round(self.acceptance, 6),
            "seconds": round(self.seconds, 3),
            "scenarios_per_second": round(self.drawn / self.seconds, 2) if self.seconds else None,
            "confidence": CONFIDENCE,
            "distribution": DISTRIBUTION,
            "state_distribution": STATE_DISTRIBUTION,
            **(
                {"torque_limit_distribution": TORQUE_LIMIT}
                if any(s.torque_limit is not None for s in self.scenarios)
                else {}
            ),
            "properties": {n: p.to_json() for n, p in self.properties.items()},
        }


def run_iid(
    base: Scenario,
    law: str,
    n: int,
    seed: int,
    names: tuple[str, ...] = catalog.TRACE_PROPERTIES,
    progress: Callable[[int, int], None] | None = None,
    audit: Audit | None = None,
    requirements: tuple[stl.Requirement, ...] = (),
) -> IidResult:
    """Draw ``n`` scenarios around ``base`` under ``law``, simulate and judge each.

    Parameters
    ----------
    base
        The scenario the distribution is centred on (its values are the ``keep`` branches).
    law
        The adaptation law every draw runs.
    n
        Number of accepted draws.
    seed
        Seed of numpy's ``Generator``: the same seed gives the same draws.
    names
        Properties to judge: trace properties on each draw's run, state properties at the
        draw's one state (:func:`draw_states`).
    progress
        Called with the draws judged so far and ``n``.
    audit
        Where each draw's run and state are audited (:mod:`verification.rechecks._audit`), if given.
    requirements
        The STL requirements among ``names``.

    Raises
    ------
    ValueError
        If ``n < 1``.
    """
    if n < 1:
        raise ValueError(f"the i.i.d. phase needs at least 1 draw, got {n}")
    traced = tuple(p for p in names if p not in catalog.STATE_PROPERTIES)
    stated = tuple(p for p in names if p in catalog.STATE_PROPERTIES)
    start = time.perf_counter()
    drawn, refused, _ = draw_scenarios(base, law, n, seed)
    states = draw_states(drawn, seed)[0] if stated else [None] * len(drawn)
    kinds = ("holds", "violated", "inconclusive", "not testable", "not applicable")
    counts = {p: dict.fromkeys(kinds, 0) for p in (*traced, *stated)}
    violating: dict[str, list[tuple[Scenario, SampledStates | None, Verdict]]] = {
        p: [] for p in counts
    }
    steps: dict[str, list[int]] = {}  # proof_steps: per step, [judged, violated]
    for i, (scenario, state) in enumerate(zip(drawn, states, strict=True), 1):
        verdicts: dict[str, Verdict] = {}
        if traced:
            _, verdicts = judged_run(audit, scenario, traced, requirements=requirements)
        found = {}
        if state is not None:
            found = judged_states(audit, scenario, state, stated)
        for name, verdict in (*verdicts.items(), *found.items()):
            counts[name][verdict.status] += 1
            if verdict.violated:
                own = state if name in stated else None
                violating[name].append((scenario, own, replace(verdict, series=None)))
        judged_steps = found.get("proof_steps")
        if state is not None and judged_steps and judged_steps.status in ("holds", "violated"):
            for step, margin in properties.proof_margins(scenario, state).items():
                tally = steps.setdefault(step, [0, 0])
                tally[0] += 1
                tally[1] += bool(np.any(margin < 0))
        if progress is not None:
            progress(i, n)
    figures = {}
    for name, c in counts.items():
        judged_n = c["holds"] + c["violated"]
        bound = clopper_pearson_upper(c["violated"], judged_n) if judged_n else None
        figures[name] = IidProperty(
            judged_n,
            c["violated"],
            c["inconclusive"],
            c["not testable"],
            bound,
            c["not applicable"],
            _step_figures(steps) if name == "proof_steps" and steps else None,
        )
    return IidResult(
        seed,
        len(drawn),
        refused,
        time.perf_counter() - start,
        figures,
        {p: tuple(v) for p, v in violating.items()},
        tuple(drawn),
        tuple(st for st in states if st is not None),
    )


def _step_figures(steps: dict[str, list[int]]) -> dict[str, dict[str, Any]]:
    return {
        step: {"n": n, "violations": k, "upper_95": clopper_pearson_upper(k, n)}
        for step, (n, k) in steps.items()
    }


def describe(figure: dict[str, Any]) -> str:
    """``0 of 10,000; p <= 3.0e-4`` for a property's i.i.d. entry (as in ``summary.json``).

    Where draws could not be judged, the figure says so and what it is conditional on:
    ``0 of 1,120 judged (56.0% of 2,000 draws); p <= 2.7e-3 given judged``.
    """
    n, k, bound = figure.get("n"), figure.get("violations"), figure.get("upper_95")
    unjudged = figure.get("inconclusive") or 0
    if not isinstance(n, int) or not n or not isinstance(bound, int | float):
        return "no i.i.d. draw judged" + (f" ({unjudged:,} could not be)" if unjudged else "")
    mantissa, exponent = f"{bound:.1e}".split("e")
    if not unjudged:
        return f"{k:,} of {n:,}; p ≤ {mantissa}e{int(exponent)}"
    share = n / (n + unjudged)
    return (
        f"{k:,} of {n:,} judged ({share:.1%} of {n + unjudged:,} draws); "
        f"p ≤ {mantissa}e{int(exponent)} given judged"
    )
