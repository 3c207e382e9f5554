"""A claim's evidence: the searches' summaries read, the numerical checks run, the headline's areas.

Each reader turns one kind of source (``summary.json``, the plant's workspace checks, the
paper's own runs, ``feasible-set.json``) into :class:`Evidence` for one claim and column; how
the evidence becomes a status is :mod:`._registry`'s.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass
from functools import cache
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from controller import SCENARIOS, Scenario
from controller.designs import design_of
from verification import catalog
from verification.claims._model import (
    ANY_LAW,
    CLAIM_STATUSES,
    CONSTANT_BARRIER,
    Claim,
    Evidence,
    TorqueLimit,
    _finite,
)
from verification.properties import (
    WORKSPACE_CHECKS,
    WORKSPACE_DRAWS,
    NumericalResult,
    random_workspace,
    workspace,
)
from verification.scenarios import SampledStates
from verification.search import PAPER_DESIGN, Summary

if TYPE_CHECKING:
    from verification.simulation import Trace

# -- the searches --------------------------------------------------------------------------


@dataclass(frozen=True)
class Search:
    """One ``summary.json``, read: its folder and its typed content."""

    folder: Path
    summary: Summary

    @property
    def scenario(self) -> str:
        return self.summary.scenario

    @property
    def law(self) -> str:
        return self.summary.law

    @property
    def design(self) -> str:
        """The summary's ``design``; summaries written before designs existed are the paper's."""
        return self.summary.design

    @property
    def torque_limit(self) -> TorqueLimit:
        """The actuators' limit its base scenario had (``None``: none)."""
        return self.summary.torque_limit


def read_summary(path: Path) -> Summary:
    """A ``summary.json``, checked for the fields the registry and the tables read.

    Raises
    ------
    ValueError
        Naming the file and what is wrong with it (a :class:`SummaryError`).
    """
    return Summary.read(path)


def read_searches(check_folder: Path) -> list[Search]:
    """Every ``summary.json`` of ``check_folder`` and of its folders, read and checked.

    ``check_folder`` is a check's ``--out`` folder or a folder of them (a campaign's ``cells``).

    Raises
    ------
    FileNotFoundError
        If there is none.
    ValueError
        If one is not a summary.
    """
    own = check_folder / "summary.json"
    found = [own] * own.is_file() + sorted(check_folder.glob("*/summary.json"))
    if not found:
        raise FileNotFoundError(
            f"no summary.json in {check_folder} or in its folders: give a check's --out folder, "
            "or a folder of them"
        )
    return [Search(path.parent, read_summary(path)) for path in found]


def relative(target: Path, start: Path) -> str:
    """``target`` as a POSIX path relative to the folder ``start``."""
    return Path(os.path.relpath(target.resolve(), start.resolve())).as_posix()


def _searched(
    claim: Claim,
    name: str,
    law: str,
    searches: list[Search],
    base: Path,
    limit: TorqueLimit = None,
) -> list[Evidence]:
    """The summaries' evidence on property ``name`` for ``claim`` under ``law`` and ``limit``.

    Only searches whose base had that torque limit count (none: the ideal actuator the theorem
    assumes). A scenario of the claim's space that no summary covers is ``not measured``.
    """
    out = []
    for scenario in claim.space.scenarios:
        covering = [
            s
            for s in searches
            if s.scenario == scenario
            and s.law == law
            and s.torque_limit == limit
            and s.design in claim.space.designs
            and name in s.summary.properties
        ]
        if not covering:
            out.append(
                Evidence(
                    name,
                    scenario,
                    law,
                    PAPER_DESIGN,
                    "not measured",
                    "no summary",
                    torque_limit=limit,
                )
            )
        for search in covering:
            entry = search.summary.properties[name]
            status = entry.status
            if status not in CLAIM_STATUSES:
                raise ValueError(
                    f"{search.folder / 'summary.json'}: unknown status {status!r} of {name}"
                )
            json_name = entry.counterexample
            detail = entry.detail
            counts = True
            iid: Any = entry.iid
            # A claim about one step of the proof reads the i.i.d. figure of that step, when the
            # phase counted the steps apart.
            own: Any = None
            if claim.step and name == "proof_steps" and isinstance(iid, dict):
                own = iid.get("steps", {}).get(claim.step)
            if claim.step and name == "proof_steps" and status == "violated":
                counts = detail.startswith(claim.step)
                if not counts and isinstance(own, dict) and own.get("violations"):
                    # Seen at this step by the i.i.d. draws, confirmed only at another one.
                    counts, status = True, "unresolved"
                    detail = (
                        f"{own['violations']} i.i.d. draws violated {claim.step}, not re-checked "
                        f"(the counterexample is at another step): {detail}"
                    )
                elif not counts:
                    detail = f"violated at another step, says nothing on {claim.step}: {detail}"
            iid = own if isinstance(own, dict) else iid
            margin = entry.min_margin
            certified = _certified(search.folder / json_name) if json_name else None
            out.append(
                Evidence(
                    name,
                    scenario,
                    law,
                    search.design,
                    status,
                    detail,
                    relative(search.folder / "summary.json", base),
                    relative(search.folder / json_name, base) if json_name else None,
                    _finite(margin),
                    dict(iid) if isinstance(iid, dict) else None,
                    counts,
                    limit,
                    certified,
                )
            )
    return out


def _certified(path: Path) -> bool | None:
    """Whether the counterexample file's certificate certifies it; ``None`` without one.

    Raises
    ------
    ValueError
        If the file holds a certificate that is not one (naming the file).
    """
    from verification.rechecks import Certificate

    if not path.is_file():
        return None
    record = json.loads(path.read_text(encoding="utf-8"))
    entry = record.get("certificate") if isinstance(record, dict) else None
    if entry is None:
        return None
    try:
        return Certificate.from_json(entry).certified
    except ValueError as error:
        raise ValueError(f"{path}: {error}") from error


# -- the numerical checks ----------------------------------------------------------------

#: The numerical checks a claim may name, and what each computes. ``run:<property>`` takes any
#: trace property of :data:`verification.catalog.TRACE_PROPERTIES`.
NUMERICAL_CHECKS = {
    "property-1": "Mx symmetric, equal to (J M^-1 J^T)^-1 and positive definite, within "
    "rounding, at a grid of states of the region (positions x velocities) and at 10,000 i.i.d. "
    "states (positions uniform on the region's box, velocities uniform on [-1, 1]^2 m/s)",
    "property-2": "Mx_dot (central differences along the motion) - 2 Cx skew-symmetric, at the "
    "same states",
    "property-3": "Mx phi1 + Cx phi2 = psi(phi1, phi2, x, xdot) theta for random phi1, phi2, "
    "theta, at the same states",
    "run:<property>": "that trace property on the base scenario's own run, integrated by the "
    "fast path and by DOP853 at rtol 1e-10 (unresolved if they disagree)",
    "run:tracking": "not testable: the envelopes of |z_i| over the last two periods of the "
    "reference, which fall for loops that do not converge too; violated if the run ended early",
    "run:signals": "the run completes with theta_hat and tau finite at every step",
    "run:torque": "the run completes with the law's torque finite at every step; the detail "
    "gives its peak |tau_i| per joint, the limit an actuator needs for the run's accepted steps",
    "run:(19) ... run:(32)": "that step of the proof at 120 states of the base scenario's run, "
    "against finite differences",
    "feasible-set": "guaranteed area of the paper's design over that of the constant-barrier "
    "design, from feasible-set.json",
}

#: Samples of a paper run at which the proof's steps are checked (evenly spread over it).
RUN_SAMPLES = 120


@cache
def paper_run(
    scenario: str,
    law: str,
    independent: bool = False,
    limit: TorqueLimit = None,
    design: str = PAPER_DESIGN,
) -> Trace:
    """The base scenario's own run under ``law``, with actuators limited to ``limit`` if given.

    Under another ``design`` than the paper's, the base is the campaign's
    (:func:`verification.scenarios.design_base`). The run is on the fast path, or with
    ``independent`` by DOP853 at the confirming tolerances
    (:func:`verification.rechecks.confirming_trace`).
    """
    from verification.rechecks import confirming_trace
    from verification.scenarios import design_base
    from verification.simulation import simulate

    base = design_base(scenario, design, law=law, torque_limit=limit)
    return confirming_trace(base) if independent else simulate(base)


def tracking(trace: Trace) -> NumericalResult:
    """ "The tracking error converges" (Figs. 1, 3, 5, 6) on the paper's run: ``not testable``.

    The evidence comes with the figures that show why.

    The finite-horizon consequence within reach, ``max |z_i|`` over the last period of the
    reference below that over the period before, holds for loops that do not converge too
    (as :func:`verification.properties.convergence` finds of Theorem 1 (iv)), so the run's
    envelopes are reported and the claim is ``not testable``. A run that ended early, which
    shows the error not converging, is ``violated``; one shorter than two periods is refused.

    Why, with the figures: docs/explanation/statuses.md (Not testable: convergence).
    """
    period = 2 * math.pi / trace.scenario.reference.max_rate()
    horizon = trace.scenario.horizon
    if horizon < 2 * period:
        raise ValueError(
            f"a run of {horizon:.4g} s is shorter than two periods ({2 * period:.4g} s)"
        )
    if not trace.status.completed:
        return NumericalResult("violated", -1.0, f"the run ended early: {trace.status}")
    t, z = np.asarray(trace.t), np.abs(np.asarray(trace.z))
    last = z[t >= t[-1] - period].max(axis=0)
    before = z[(t >= t[-1] - 2 * period) & (t < t[-1] - period)].max(axis=0)
    detail = (
        f"max |z| over the last period {np.round(last * 1e3, 3).tolist()} mm, over the one "
        f"before {np.round(before * 1e3, 3).tolist()} mm (ratio "
        f"{np.round(last / before, 3).tolist()}); loops that do not converge show the same fall "
        "on this horizon"
    )
    return NumericalResult("not testable", 0.0, detail)


def signals(trace: Trace) -> NumericalResult:
    """``theta_hat`` and ``tau`` bounded on the run (Fig. 4).

    On a finite horizon this means the run completed (it did not stop at the barrier or
    diverge) with both finite at every step.
    """
    theta_hat, tau = np.asarray(trace.theta_hat), np.asarray(trace.tau)
    finite = bool(np.all(np.isfinite(theta_hat)) and np.all(np.isfinite(tau)))
    ok = finite and trace.status.completed
    detail = (
        f"max |theta_hat| {np.round(np.max(np.abs(theta_hat), axis=0), 4).tolist()} kg, "
        f"max |tau| {np.round(np.max(np.abs(tau), axis=0), 4).tolist()} N m; run {trace.status}"
    )
    return NumericalResult("holds" if ok else "violated", 1.0 if ok else -1.0, detail)


def torque(trace: Trace) -> NumericalResult:
    """The torque a run asks of the actuators: finite to the horizon, and its peak per joint.

    ``holds`` when the run completes with the law's torque finite at every step (the paper
    shows it bounded, Fig. 4, and gives no figure); the detail gives the peak ``|tau_i|`` and
    when it comes, the limit a real actuator needs for the run to be the same at its accepted
    steps. Under a torque limit the peak is still the law's torque, the commanded one.
    """
    tau = np.abs(np.asarray(trace.tau))
    finite = bool(np.all(np.isfinite(tau)))
    ok = finite and trace.status.completed
    peak, when = tau.max(axis=0), np.asarray(trace.t)[np.argmax(tau, axis=0)]
    detail = (
        f"peak |tau| {[float(f'{v:.4g}') for v in peak]} N m at t = "
        f"{[float(f'{v:.4g}') for v in when]} s; run {trace.status}"
    )
    return NumericalResult("holds" if ok else "violated", 1.0 if ok else -1.0, detail)


def _on_run(what: str, trace: Trace) -> NumericalResult:
    """``tracking``, ``signals``, ``torque`` or a trace property's verdict on one run."""
    from verification import properties

    if what == "tracking":
        return tracking(trace)
    if what == "signals":
        return signals(trace)
    if what == "torque":
        return torque(trace)
    verdict = properties.trace_verdict(trace, what)
    detail = f"{verdict.detail}: margin {verdict.margin:.3g}" + (
        f" at t = {verdict.time:.4g} s" if math.isfinite(verdict.time) else ""
    )
    return NumericalResult(verdict.status, verdict.margin, detail)


@cache
def numerical_check(
    check: str,
    scenario: str,
    law: str,
    limit: TorqueLimit = None,
    design: str = PAPER_DESIGN,
) -> NumericalResult:
    """A ``run:`` check on the base scenario's own run under ``law`` (and torque ``limit``, and
    ``design``).

    ``run:<trace property>`` is that property's verdict on the run; ``run:tracking`` is
    :func:`tracking`, ``run:signals`` :func:`signals`, ``run:torque`` :func:`torque`. These
    judge the run as integrated by the fast path and by DOP853 at the confirming tolerances;
    ``unresolved`` when the two disagree.
    ``run:(19)`` ... ``run:(32)`` are the margins of that step of the proof
    (:func:`verification.properties.proof_margins`) at :data:`RUN_SAMPLES` states of the
    fast path's run. Computed once per process (it depends on no search).
    """
    from verification import properties
    from verification.rechecks import CONFIRM_RTOL

    what = check.removeprefix("run:")
    if what in ("tracking", "signals", "torque") or what in catalog.TRACE_PROPERTIES:
        # A statement about one run: the run is integrated twice, and both must agree.
        fast, dop853 = (
            _on_run(what, paper_run(scenario, law, i, limit, design)) for i in (False, True)
        )
        agreed = fast.status == dop853.status
        return NumericalResult(
            fast.status if agreed else "unresolved",
            min(fast.margin, dop853.margin),
            f"{fast.detail}; DOP853 rtol={CONFIRM_RTOL:g}: "
            + ("the same" if fast.detail == dop853.detail else dop853.detail)
            + ("" if agreed else f" ({dop853.status}: the integrators disagree)"),
        )
    trace = paper_run(scenario, law, False, limit, design)
    picks = np.linspace(0, len(trace.t) - 1, RUN_SAMPLES).astype(int)
    y = np.column_stack((trace.q, trace.qdot, trace.theta_hat))[picks]
    states = SampledStates(np.asarray(trace.t)[picks], y)
    margins = properties.proof_margins(trace.scenario, states)
    if what not in margins:
        raise ValueError(f"unknown check {check!r}: no step {what} among {', '.join(margins)}")
    margin = margins[what]
    # A step is a statement on the barrier's domain: a sample at the barrier (the last one of
    # a run that stopped there) is outside it, and its margin is undefined.
    domain = design_of(trace.scenario).inside(np.asarray(trace.xi)[picks])
    undefined = domain & ~np.isfinite(margin)
    if undefined.any() or not domain.any():
        where = states.t[undefined][0] if undefined.any() else math.nan
        return NumericalResult(
            "inconclusive",
            math.nan,
            f"{what} is undefined at {int(undefined.sum())} of {RUN_SAMPLES} states of the run "
            f"inside the barrier's domain (first at t = {where:.4g} s)"
            if undefined.any()
            else f"{what}: none of the run's {RUN_SAMPLES} states is inside the barrier's domain",
        )
    k = int(np.flatnonzero(domain)[np.argmin(margin[domain])])
    status = "holds" if margin[k] >= 0 else "violated"
    outside = int((~domain).sum())
    detail = (
        f"{what} at {RUN_SAMPLES - outside} states of the run; worst margin {margin[k]:.3g} "
        f"(units of its allowance) at t = {states.t[k]:.4g} s"
        + (
            f"; {outside} at the barrier, where the run stopped (|xi| = 1), outside the step's "
            "domain and not judged"
            if outside
            else ""
        )
    )
    return NumericalResult(status, float(margin[k]), detail)


def _numerical(claim: Claim, check: str, column: str, limit: TorqueLimit = None) -> list[Evidence]:
    """The evidence of a workspace or ``run:`` check on each scenario of ``claim``'s space.

    A ``run:`` check runs each design of the space; where the paper's design is among them, the
    others are shown beside it and do not count.
    """
    designs = claim.space.designs if check.startswith("run:") else (PAPER_DESIGN,)
    out = []
    for scenario in claim.space.scenarios:
        for design in designs:
            if check in WORKSPACE_CHECKS:
                result = _workspace_check_of(check, scenario)
            else:
                result = numerical_check(check, scenario, column, limit, design)
            out.append(
                Evidence(
                    check,
                    scenario,
                    column,
                    design,
                    result.status,
                    result.detail,
                    min_margin=_finite(result.margin),
                    iid=result.iid,
                    counts=design == PAPER_DESIGN or PAPER_DESIGN not in designs,
                    torque_limit=limit,
                )
            )
    return out


@cache
def _workspace_check_of(check: str, scenario: str) -> NumericalResult:
    """:func:`workspace_check` on a named base scenario, once per process.

    A campaign rebuilds the registry as each cell ends, and these checks depend on no cell.
    """
    return workspace_check(check, SCENARIOS[scenario].make())


def workspace_check(
    check: str, scenario: Scenario, draws: int = WORKSPACE_DRAWS
) -> NumericalResult:
    """A workspace check on the grid of :func:`workspace` and on ``draws`` i.i.d. states.

    The i.i.d. states are those of :func:`random_workspace`. The check is ``violated`` if any
    state of either violates it; the i.i.d. states' count and Clopper-Pearson bound go into
    ``iid``.
    """
    from verification.iid import clopper_pearson_upper

    run = WORKSPACE_CHECKS[check]
    grid, drawn = run(workspace(scenario)), run(random_workspace(scenario, draws))
    assert drawn.margins is not None
    k = int(np.sum(drawn.margins < 0))
    figure = {"n": draws, "violations": k, "upper_95": clopper_pearson_upper(k, draws)}
    worst = grid if grid.margin <= drawn.margin else drawn
    status = "holds" if grid.status == drawn.status == "holds" else "violated"
    detail = f"grid: {grid.detail}; {draws:,} i.i.d. states: {k:,} violate it, worst {drawn.detail}"
    return NumericalResult(status, worst.margin, detail, None, figure)


# -- the headline --------------------------------------------------------------------------


def _areas(entry: Any) -> dict[str, dict[str, Any]]:
    """Per design, its entry of one scenario of ``feasible-set.json``."""
    if not isinstance(entry, dict):
        return {}
    return {k: v for k, v in entry.items() if isinstance(v, dict) and "guaranteed_area" in v}


def headline(claim: Claim, feasible_set: Path | None, base: Path) -> list[Evidence]:
    """The headline claim's evidence from ``feasible-set.json``; ``not measured`` without it.

    The file is ``{"scenarios": {scenario: {design: {"guaranteed_area", "observed_area",
    ...}}}}``, areas in m^2, as ``verification.search._feasible`` writes it.

    ``holds`` on a scenario when the paper's design's guaranteed area exceeds the
    constant-barrier design's; the detail gives both ratios, which say what "significantly"
    comes to. The ratios are computed here from the areas.

    Raises
    ------
    ValueError
        If the file is not JSON or lacks a scenario's areas.
    """
    if feasible_set is None or not feasible_set.is_file():
        return [
            Evidence(
                "feasible-set", s, ANY_LAW, PAPER_DESIGN, "not measured", "no feasible-set.json"
            )
            for s in claim.space.scenarios
        ]
    try:
        data = json.loads(feasible_set.read_text(encoding="utf-8"))
    except ValueError as error:
        raise ValueError(f"{feasible_set} is not JSON: {error}") from error
    scenarios = data.get("scenarios") if isinstance(data, dict) else None
    out = []
    for scenario in claim.space.scenarios:
        designs = _areas(scenarios.get(scenario) if isinstance(scenarios, dict) else None)
        if PAPER_DESIGN not in designs or CONSTANT_BARRIER not in designs:
            raise ValueError(
                f"{feasible_set}: no guaranteed_area of {PAPER_DESIGN} and {CONSTANT_BARRIER} "
                f"for {scenario}"
            )
        ours, theirs = designs[PAPER_DESIGN], designs[CONSTANT_BARRIER]
        ratios = {}
        for key in ("guaranteed_area", "observed_area"):
            a, b = ours.get(key), theirs.get(key)
            if isinstance(a, int | float) and isinstance(b, int | float):
                ratios[key] = a / b if b > 0 else math.inf
        ratio = ratios["guaranteed_area"]
        detail = ", ".join(
            f"{key.removesuffix('_area')} {ours[key]:.4g} m^2 vs {theirs[key]:.4g} m^2 "
            f"(ratio {value:.3g})"
            for key, value in ratios.items()
        )
        out.append(
            Evidence(
                "feasible-set",
                scenario,
                ANY_LAW,
                PAPER_DESIGN,
                "holds" if ratio > 1 else "violated",
                detail,
                summary=relative(feasible_set, base),
                min_margin=_finite(ratio - 1),
            )
        )
    return out
