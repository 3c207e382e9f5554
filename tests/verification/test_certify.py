"""The validated integrator and the certification of counterexamples (verification.rechecks).

Every enclosure is checked against a second derivation: exact solutions of fields with a
closed form (one with a kink), scipy's DOP853 and Radau at ``rtol = 1e-12`` on
``controller.vector_field``, and the harness's reference integrator on the compiled kernel.
Each containment is also required to be narrow, so that it says something.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from helpers import CORPUS
from scipy.integrate import solve_ivp

from controller import Scenario, evaluate, initial_state, paper_dynamic, paper_static, vector_field
from controller.designs import TimeVaryingAsymmetricBarrier, design_of
from verification import properties
from verification.cli import main
from verification.rechecks import (
    CERTIFY_MAX_WIDTH,
    ENCLOSE_MAX_STEP,
    ENCLOSE_RELATIVE,
    ENCLOSE_TOLERANCE,
    Certificate,
    certify,
    certify_all,
    certify_run,
    enclose,
    load,
    write_certificate,
)
from verification.simulation import integrate, simulate

#: The committed region exit of the sign-corrected law that certifies within the budget.
REGION = CORPUS / "paper-dynamic-sign-corrected-region.json"
#: How long the closed loop is enclosed against the independent solutions, in s: as far as
#: the certification of :data:`REGION` goes (it certifies at about 0.023 s).
SPAN = 0.02


def _widest(steps: int, dimension: int) -> float:
    """How wide an enclosure may be after ``steps`` steps of a flow that does not widen it.

    Narrow: each step adds at most eight times (the acceptance's slack) the larger of the
    tolerance and its fraction of the set's radius ``|R|``; the hull of ``c + A R`` (``A``
    orthogonal, ``|A_ik| <= 1``) is then at most ``2 dimension |R|`` wide.
    """
    radius = 0.0
    for _ in range(steps):
        radius += 8 * max(ENCLOSE_TOLERANCE, ENCLOSE_RELATIVE * radius)
    return 2 * dimension * radius


def _linear(v: list[Any]) -> list[Any]:
    return [-v[1] + 2 * v[2], -2 * v[1] - v[2]]


def _linear_exact(t: float) -> list[float]:
    return [math.exp(-t) * math.cos(2 * t), -math.exp(-t) * math.sin(2 * t)]


def _kinked(v: list[Any]) -> list[Any]:
    return [abs(v[0] - 1)]


def _kinked_exact(t: float) -> list[float]:
    return [t - t * t / 2 if t <= 1 else 0.5 + (t - 1) ** 2 / 2]


def _periodic(v: list[Any]) -> list[Any]:
    return [np.cos(v[0]) * v[1]]


def _periodic_exact(t: float) -> list[float]:
    return [math.exp(math.sin(t))]


@pytest.mark.parametrize(
    ("field", "start", "exact"),
    [
        (_linear, [1.0, 0.0], _linear_exact),
        (_kinked, [0.0], _kinked_exact),
        (_periodic, [1.0], _periodic_exact),
    ],
    ids=["linear", "kink-in-time", "time-varying"],
)
def test_the_enclosure_holds_the_exact_solution(field: Any, start: list[float], exact: Any) -> None:
    tube = enclose(field, start, 2.0)
    assert tube.stopped == ""
    assert tube.t[-1] == 2.0
    solution = np.array([exact(t) for t in tube.t])
    assert np.all(tube.lower <= solution) and np.all(solution <= tube.upper)
    assert np.max(tube.upper - tube.lower) <= _widest(len(tube.t) - 1, len(start))


def test_the_kink_is_crossed_at_order_2_and_still_enclosed() -> None:
    """At ``t = 1`` the field ``|t - 1|`` has a kink: the steps there fall back to order 2
    and the step boxes still hold the exact solution on their spans."""
    tube = enclose(_kinked, [0.0], 2.0)
    for k in range(len(tube.t) - 1):
        middle = 0.5 * (tube.t[k] + tube.t[k + 1])
        value = _kinked_exact(middle)[0]
        assert tube.step_lower[k, 0] <= value <= tube.step_upper[k, 0]


def _one_rate(v: list[Any]) -> list[Any]:
    """``b' = -b`` whichever way ``a > 0`` goes: both outcomes pick the same constant."""
    rate = np.where(v[1] > 0, 1.0, 1.0)
    return [0 * v[1], -rate * v[2]]


def _kinked_rate(v: list[Any]) -> list[Any]:
    """``b' = |a| - b``, with ``|a|`` written as a comparison: a kink at ``a = 0``."""
    return [0 * v[1], np.where(v[1] > 0, v[1], -v[1])[()] - v[2]]


def _kinked_later(v: list[Any]) -> list[Any]:
    """The outcomes of ``a > 0`` pick the same constant, then, asked again, ``a`` or ``-a``."""
    rate = np.where(v[1] > 0, 1.0, 1.0)
    return [0 * v[1], rate * (np.where(v[1] > 0, v[1], -v[1])[()] - v[2])]


@pytest.mark.parametrize(
    ("field", "smooth"),
    [(_one_rate, True), (_kinked_rate, False), (_kinked_later, False)],
    ids=["same-constant", "kink", "apart-later"],
)
def test_a_comparison_whose_outcomes_apply_the_same_operations_is_no_kink(
    field: Any, smooth: bool
) -> None:
    """``a`` is a ball about 0 for all time, so ``a > 0`` is never decided. Where both
    outcomes apply the same operations the field is one formula, stepped at full order; where
    they part, at once or later, it has a kink, and is stepped at order 2. The solutions stay
    enclosed either way."""
    import flint

    spread = 1e-9
    tube = enclose(field, [flint.arb(0, spread), 1.0], 1.0)
    assert tube.stopped == "" and tube.t[-1] == 1.0
    decay = np.exp(-tube.t)
    for a in (-spread, 0.0, spread):
        exact = decay if smooth else decay + abs(a) * (1 - decay)
        assert np.all(tube.lower[:, 1] <= exact) and np.all(exact <= tube.upper[:, 1])
    steps = len(tube.t) - 1
    # At full order the remainder of a step of 2e-2 s is about 2e-2^11 / 11!, far below the
    # tolerance: the steps double from 2e-4 s to the longest allowed and stay there.
    full_order = 1.0 / ENCLOSE_MAX_STEP + math.log2(100) + 1  # and a last, shorter one
    # At order 2 the remainder h^2 / 2 [y''] is as wide as h^2 / 2 times the range of
    # y'' = b over the step, h |b'| <= h: the steps are of about (16 tolerance)^(1/3) s, the
    # width a step may add being 8 times the tolerance.
    order_2 = 1.0 / (16 * ENCLOSE_TOLERANCE) ** (1 / 3)
    if smooth:
        assert steps <= full_order
    else:
        assert steps > order_2 / 2


def test_an_enclosure_refuses_an_empty_state() -> None:
    with pytest.raises(ValueError, match="needs a state"):
        enclose(_linear, [], 1.0)


@pytest.mark.parametrize("settings", [{"until": -1.0}, {"budget": 0.0}, {"max_width": -1.0}])
def test_a_certification_refuses_settings_that_mean_nothing(settings: dict[str, float]) -> None:
    with pytest.raises(ValueError, match="certify needs 0 <= until < inf"):
        certify_run(paper_static(), "region", **settings)


@pytest.fixture(scope="module")
def closed_loop() -> tuple[Any, Any]:
    _, scenario, _ = load(REGION)
    y0 = initial_state(scenario)

    def field(v: list[Any]) -> list[Any]:
        return list(vector_field(scenario, v[0], np.array(v[1:], dtype=object)))

    return scenario, enclose(field, list(y0), SPAN)


@pytest.mark.parametrize("method", ["DOP853", "Radau"])
def test_the_closed_loop_enclosure_holds_scipy_solutions(
    closed_loop: tuple[Any, Any], method: str
) -> None:
    scenario, tube = closed_loop
    assert tube.stopped == "" and tube.t[-1] == SPAN
    solution = solve_ivp(
        lambda t, y: vector_field(scenario, t, y),
        (0.0, SPAN),
        initial_state(scenario),
        method=method,
        rtol=1e-12,
        atol=1e-14,
        dense_output=True,
    )
    at_ends = solution.sol(tube.t).T
    # scipy's error: rtol |y| per step at most, summed over its steps (the flow amplifies it
    # by at most exp(20 / s x 0.02 s) < 2 here, the field's spectral radius being below 20/s).
    slack = 2 * len(solution.t) * 1e-12 * (1.0 + np.abs(at_ends))
    assert np.all(tube.lower - slack <= at_ends) and np.all(at_ends <= tube.upper + slack)
    middles = 0.5 * (tube.t[:-1] + tube.t[1:])
    inside = solution.sol(middles).T
    assert np.all(tube.step_lower <= inside) and np.all(inside <= tube.step_upper)
    assert np.max(tube.upper - tube.lower) <= _widest(len(tube.t) - 1, 6)


def test_the_closed_loop_enclosure_holds_the_compiled_kernels_reference(
    closed_loop: tuple[Any, Any],
) -> None:
    """The fast path's kernel is an implementation of its own: its DOP853 solution at
    ``rtol = 1e-12`` lies in the step boxes of ``controller/``'s enclosure."""
    scenario, tube = closed_loop
    run = integrate(
        scenario.replace(horizon=SPAN),
        method="DOP853",
        rtol=1e-12,
        atol=1e-14,
        max_evaluations=100_000,
        compiled=True,
    )
    assert run.outcome == "completed"
    k = np.clip(np.searchsorted(tube.t, run.t, side="right") - 1, 0, len(tube.t) - 2)
    slack = 1e-11 * (1.0 + np.abs(run.y))
    assert np.all(tube.step_lower[k] - slack <= run.y) and np.all(
        run.y <= tube.step_upper[k] + slack
    )


def _first_crossing(scenario: Scenario) -> tuple[float, float]:
    """The fast path's last sample inside the region and first outside, in s."""
    trace = simulate(scenario)
    verdict = properties.trace_verdict(trace, "region")
    assert verdict.series is not None
    t = trace.t if verdict.series_time is None else verdict.series_time
    first = int(np.argmax(verdict.series < 0))
    assert first > 0, "the run starts outside"
    return float(t[first - 1]), float(t[first])


def test_a_committed_region_exit_is_certified_at_its_crossing() -> None:
    certificate = certify(REGION)
    assert certificate.certified, certificate.reason
    assert certificate.margin[1] < 0
    assert certificate.width < CERTIFY_MAX_WIDTH
    # The true exit lies after the fast path's last sample inside; the certificate comes at
    # the first step end after it whose margin is enclosed below zero, at most a step later.
    before, after = _first_crossing(load(REGION)[1])
    assert before <= certificate.time <= after + ENCLOSE_MAX_STEP
    assert certificate.time <= json.loads(REGION.read_text())["time"]


@pytest.mark.slow
def test_a_torque_limited_region_exit_is_certified_across_the_cuts_kinks() -> None:
    """The same start with the actuators cut to 0.5 N m: the cut, ``(|tau + L| - |tau - L|)
    / 2`` on balls, has kinks where ``|tau_i| = L_i``; the steps that meet one are of order 2,
    and the exit still certifies, after the fast path's last sample inside (about 1 min)."""
    limited = load(REGION)[1].replace(torque_limit=(0.5, 0.5))
    certificate = certify_run(limited, "region")
    assert certificate.certified, certificate.reason
    assert certificate.margin[1] < 0
    assert "order 2 across a kink" in certificate.reason
    before, after = _first_crossing(limited)
    assert before <= certificate.time <= after + ENCLOSE_MAX_STEP


def test_a_lyapunov_increase_is_certified_where_radau_sees_it() -> None:
    """The committed campaign's (32) violation of the printed law under the constant barrier,
    from rest at ``xd(0)``: ``W = V2 + int (rho + v^T Kv v)`` grows from the start. The
    certified margin's enclosure holds the margin Radau (``rtol = 1e-12``) gives at that time."""
    scenario = paper_dynamic().replace(design="constant-barrier", initial_position=(0.14, 0.0))
    certificate = certify_run(scenario, "lyapunov", until=0.01)
    assert certificate.certified, certificate.reason
    kz, kv = np.asarray(scenario.gains.Kz), np.asarray(scenario.gains.Kv)

    def with_dissipation(t: float, y: Any) -> Any:
        s = evaluate(scenario, t, y[0:2], y[2:4], y[4:6])
        rho = np.sum(design_of(scenario).dissipation(s.xi, kz))
        return np.concatenate((vector_field(scenario, t, y[:6]), [rho + np.sum(kv * s.v**2)]))

    y0 = initial_state(scenario)
    solution = solve_ivp(
        with_dissipation, (0.0, certificate.time), [*y0, 0.0], method="Radau", rtol=1e-12,
        atol=1e-15,
    )  # fmt: skip
    y = solution.y[:, -1]
    v2 = evaluate(scenario, certificate.time, y[0:2], y[2:4], y[4:6]).V2
    v20 = evaluate(scenario, 0.0, y0[0:2], y0[2:4], y0[4:6]).V2
    margin = (v20 - (v2 + y[6])) / v20
    # Radau's error in W: rtol |W| per step at most, summed over its steps.
    slack = len(solution.t) * 1e-12 * 2
    assert certificate.margin[0] - slack <= margin <= certificate.margin[1] + slack
    assert margin < 0


def test_a_run_that_stays_inside_is_not_certified() -> None:
    """A planted 'counterexample' of the region whose run stays inside: the margin's
    enclosure stays above zero, and the reason says so."""
    scenario = paper_static().replace(law="sign-corrected")
    certificate = certify_run(scenario, "region", until=0.05)
    assert certificate.outcome == "not certified"
    assert "never lay below zero up to t = 0.05" in certificate.reason
    assert certificate.margin[0] > 0


def test_a_start_at_the_barrier_is_never_certified() -> None:
    """``xi_1(0) = 0.99`` and the hand moving out at 1 m/s: the field grows without bound at
    the barrier, the steps shrink with it, and the run stops before any margin is decided,
    saying why (here the budget; closer in, no a priori enclosure or the width)."""
    scenario = paper_static().replace(initial_position=(0.1499, 0.0), initial_velocity=(1.0, 0.0))
    for name in ("barrier", "constraint", "region"):
        certificate = certify_run(scenario, name, budget=5.0)
        assert certificate.outcome == "not certified"
        assert any(
            why in certificate.reason
            for why in ("budget", "a priori enclosure", "widened", "undefined", "branches")
        ), certificate.reason
        assert certificate.margin[0] > 0
        assert certificate.time < 1e-3


def test_a_property_of_no_state_is_not_certified_and_says_why() -> None:
    certificate = certify_run(paper_static(), "convergence")
    assert certificate.outcome == "not certified"
    assert "convergence is not a property" in certificate.reason
    assert certificate.steps == 0


def test_replay_certify_prints_the_account_and_writes_the_certificate(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    copy = tmp_path / REGION.name
    copy.write_text(REGION.read_text())
    assert main(["replay", str(copy), "--certify"]) == 1
    printed = capsys.readouterr().out
    assert "is the violation certain? certified at t = " in printed, printed
    written = json.loads(copy.read_text())
    assert written["certificate"]["outcome"] == "certified"
    assert written["certificate"]["margin"][1] < 0
    assert written["outcome"] == json.loads(REGION.read_text())["outcome"]
    again = certify_all(tmp_path)
    assert list(again) == [copy]
    write_certificate(copy, again[copy])
    assert Certificate.from_json(json.loads(copy.read_text())["certificate"]) == again[copy]


@pytest.mark.parametrize(
    ("change", "named"),
    [
        ({"steps": "many"}, "'steps'"),
        ({"outcome": "likely"}, "'outcome'"),
        ({"margin": [0]}, "'margin'"),
    ],
)
def test_a_malformed_certificate_entry_is_refused_naming_its_field(
    change: dict[str, Any], named: str
) -> None:
    entry = Certificate(
        "region", "certified", "why", 0.1, (-1.0, -0.5), 1e-6, 3, 1.0, "m"
    ).to_json()
    with pytest.raises(ValueError, match=named):
        Certificate.from_json({**entry, **change})


def test_replay_certify_refuses_another_design(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["replay", str(REGION), "--certify", "--design", "quadratic"]) == 2
    assert "--certify encloses the file's own run" in capsys.readouterr().err


def test_certify_writes_a_certificate_per_confirmed_file_saying_why_where_it_cannot_enclose(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """A folder: the region exit is certified; a proof_steps file (a property of sampled
    states, not of one run's margin) and a blow-up (which no enclosure follows) are not, each
    without an integration and saying why; a file a re-check did not confirm is skipped."""
    steps = CORPUS / "paper-static-paper-proof-steps.json"
    (tmp_path / REGION.name).write_text(REGION.read_text())
    confirmed = json.loads(steps.read_text()) | {"outcome": "confirmed"}
    (tmp_path / steps.name).write_text(json.dumps(confirmed))
    blow_up = json.loads(REGION.read_text()) | {"kind": "finite-time blow-up"}
    (tmp_path / "blow-up.json").write_text(json.dumps(blow_up))
    unconfirmed = json.loads(REGION.read_text()) | {"outcome": "inconclusive"}
    (tmp_path / "unconfirmed.json").write_text(json.dumps(unconfirmed))
    assert main(["certify", str(tmp_path)]) == 0
    printed = capsys.readouterr()
    assert f"{tmp_path / REGION.name}: certified at t = " in printed.out
    assert "unconfirmed.json: skipped (region: not a confirmed violation)" in printed.out
    assert "1 certified of 4 files" in printed.err
    written = {p.name: json.loads(p.read_text()) for p in tmp_path.glob("*.json")}
    assert written[REGION.name]["certificate"]["outcome"] == "certified"
    for name, why in (
        (steps.name, "the proofs decide its steps"),
        ("blow-up.json", "no enclosure"),
    ):
        certificate = Certificate.from_json(written[name]["certificate"])
        assert certificate.outcome == "not certified" and certificate.steps == 0, name
        assert why in certificate.reason, certificate.reason
    assert "certificate" not in written["unconfirmed.json"]
    assert main(["certify", str(tmp_path / "nothing")]) == 2
    assert "no such file or folder" in capsys.readouterr().err
    assert main(["certify", str(tmp_path), "--budget", "0"]) == 2


def test_the_claims_matrix_says_certified_only_where_a_counting_file_is(tmp_path: Path) -> None:
    """The figure of a violated cell reads the certificate in its counterexample file; a file
    without one says nothing more, and a malformed one is refused with the file named."""
    from verification.claims import Claim, Source, Space, build_registry

    claim = Claim("c", Source("Section III"), "x", ("region",), Space(("paper-dynamic",)))
    folder = tmp_path / "a"
    folder.mkdir()
    record = json.loads(REGION.read_text())
    summary = {
        "scenario": "paper-dynamic",
        "law": "sign-corrected",
        "seed": 0,
        "examples": 3,
        "seconds": 1.0,
        "properties": {"region": {"status": "violated", "json": REGION.name}},
    }
    (folder / "summary.json").write_text(json.dumps(summary))
    (folder / REGION.name).write_text(json.dumps(record))

    def figure() -> str:
        registry = build_registry(tmp_path, tmp_path, claims=(claim,))
        return registry.claims[0].cells["sign-corrected"].figure

    assert figure() == "confirmed"
    certificate = Certificate("region", "certified", "r", 0.02, (-2.0, -1.0), 1e-9, 5, 2.0, "m")
    (folder / REGION.name).write_text(json.dumps({**record, "certificate": certificate.to_json()}))
    assert figure() == "confirmed, certified"
    not_yet = {**certificate.to_json(), "outcome": "not certified"}
    (folder / REGION.name).write_text(json.dumps({**record, "certificate": not_yet}))
    assert figure() == "confirmed"
    (folder / REGION.name).write_text(json.dumps({**record, "certificate": {"outcome": 1}}))
    with pytest.raises(ValueError, match=REGION.name):
        figure()


def _committed_counterexamples() -> list[tuple[Path, dict[str, Any]]]:
    from helpers import REPORTS

    cells = REPORTS / "campaign" / "cells"
    paths = sorted(p for p in cells.rglob("*.json") if p.name != "summary.json")
    return [(p, json.loads(p.read_text())) for p in paths]


def test_every_committed_violation_of_the_printed_law_is_certified_or_says_why_not() -> None:
    """Each confirmed counterexample of law (28) as printed, without a torque limit, has a
    certificate in its file: certified, or not with the reason; one not integrated at all is
    of a kind no enclosure can reach (the run's end at the barrier or a blow-up) or of a
    property that is not one run's margin (proof_steps, decided pointwise by the proofs)."""
    from verification.rechecks import AT_THE_BARRIER, CERTIFIABLE

    printed = [
        (path, record)
        for path, record in _committed_counterexamples()
        if record.get("outcome") == "confirmed"
        and record["scenario"].get("law") == "paper"
        and record["scenario"].get("torque_limit") is None
    ]
    assert printed, "no committed counterexample of the printed law"
    certified = 0
    for path, record in printed:
        certificate = Certificate.from_json(record["certificate"])
        certified += certificate.certified
        assert certificate.certified or certificate.reason, path
        if certificate.steps == 0 and not certificate.certified:  # not integrated: why
            assert record["property"] not in CERTIFIABLE or record["kind"] in AT_THE_BARRIER, path
    assert certified, "not one printed-law violation is certified"


def _certified_files() -> list[Path]:
    return [
        path
        for path, record in _committed_counterexamples()
        if record.get("certificate", {}).get("outcome") == "certified"
    ]


@pytest.mark.slow
@pytest.mark.parametrize(
    "path", _certified_files(), ids=lambda p: p.parent.name[:40] + "/" + p.name
)
def test_every_committed_certificate_is_derived_again(path: Path) -> None:
    """CI encloses each committed certified violation again, with time to spare (the budget
    only ends an enclosure early; it never changes a step), and finds it certified at the
    same step."""
    committed = Certificate.from_json(json.loads(path.read_text())["certificate"])
    again = certify(path, budget=600.0)
    assert again.certified, again.reason
    assert (again.time, again.steps) == (committed.time, committed.steps)
    assert again.margin[1] < 0


def _jumping_rate(v: list[Any]) -> list[Any]:
    """``b' = -b`` where ``a > 0``, ``-2 b`` elsewhere: a field with a jump at ``a = 0``."""
    return [0 * v[1], np.where(v[1] > 0, -v[2], -2 * v[2])[()]]


def test_across_a_jump_the_enclosure_misses_a_solution() -> None:
    """Why certification needs a continuous field: from ``a`` in a ball about 0, the
    solutions with ``a > 0`` decay as ``e^-t``, the rest as ``e^-2t``; the mean-value form
    bounds their difference by the branches' Jacobians (0 in ``a``), which the jump escapes,
    and the enclosure holds only the centre's branch."""
    import flint

    tube = enclose(_jumping_rate, [flint.arb(0, 1e-9), 1.0], 1.0)
    assert tube.lower[-1, 1] <= math.exp(-2.0) <= tube.upper[-1, 1]
    assert not tube.lower[-1, 1] <= math.exp(-1.0) <= tube.upper[-1, 1]


class _OffsetSlope(TimeVaryingAsymmetricBarrier):
    """The paper's barrier with ``E'`` raised by 0.1: ``E'(0) = 0.1``."""

    name = "planted-offset-slope"

    def shape_slope(self, xi: Any) -> Any:
        return super().shape_slope(xi) + 0.1


class _SignSlope(TimeVaryingAsymmetricBarrier):
    """The paper's barrier with ``0.1 sign(xi)`` added to ``E'``: 0 at 0, a jump across it."""

    name = "planted-sign-slope"

    def shape_slope(self, xi: Any) -> Any:
        sign = np.where(xi > 0, 1.0, np.where(xi < 0, -1.0, 0.0))
        return super().shape_slope(xi) + 0.1 * sign


@pytest.mark.parametrize(
    ("design", "why"),
    [(_OffsetSlope(), "E'(0) = "), (_SignSlope(), "one smooth function")],
    ids=["offset", "sign"],
)
def test_a_design_whose_coupling_jumps_at_z_0_is_not_certified(design: Any, why: str) -> None:
    """Each design offered is continuous at 0; a planted one whose ``E'`` is not (the
    coupling ``g = -E'/k`` then jumps where ``k`` switches) is refused, saying why."""
    from controller.designs import designs
    from verification.rechecks import field_jump

    assert all(field_jump(d) == "" for d in designs().values())
    reason = field_jump(design)
    assert why in reason and "mean-value form" in reason, reason
    assert design.name in reason
