"""The i.i.d. phase: the Clopper-Pearson bound, the sampler against its stated distribution."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from scipy import stats

from controller import Scenario, paper_dynamic, paper_static
from verification import catalog, iid, properties
from verification.iid import (
    DISTRIBUTION,
    STATE_DISTRIBUTION,
    clopper_pearson_upper,
    draw_scenarios,
    draw_states,
    run_iid,
)
from verification.properties import Verdict
from verification.search import CheckSummary, run_check


@pytest.mark.parametrize("n", [1, 2, 5, 30, 1000, 10_000])
def test_the_bound_is_the_beta_quantile_and_the_binomial_tail(n: int) -> None:
    for k in sorted({0, 1, n // 3, n - 1, n}):
        bound = clopper_pearson_upper(k, n)
        expected = 1.0 if k == n else float(stats.beta.ppf(0.95, k + 1, n - k))
        assert bound == pytest.approx(expected, rel=1e-10, abs=1e-15)
        if k < n:  # the defining property: P(X <= k | p = bound) = 5 %
            assert stats.binom.cdf(k, n, bound) == pytest.approx(0.05, rel=1e-7)
    assert clopper_pearson_upper(0, n) == pytest.approx(1 - 0.05 ** (1 / n), rel=1e-12)


def test_the_bound_of_ten_thousand_clean_draws_is_three_in_ten_thousand() -> None:
    assert f"{clopper_pearson_upper(0, 10_000):.1e}" == "3.0e-04"


@pytest.mark.parametrize(("k", "n"), [(-1, 5), (6, 5), (0, 0)])
def test_the_bound_refuses_impossible_counts(k: int, n: int) -> None:
    with pytest.raises(ValueError, match="violations"):
        clopper_pearson_upper(k, n)


def _ks(values: list[float], cdf: object) -> float:
    return float(stats.kstest(values, cdf).pvalue)


def test_the_sampler_draws_its_stated_marginals() -> None:
    """Kolmogorov-Smirnov per continuous marginal, binomial tests per discrete choice.

    The proposal is tested (every raw draw, refused ones included): the distribution of the
    accepted scenarios is that proposal conditioned on validity, which the acceptance rate
    reports. A p-value below 1e-4 in any of the ~15 tests would be a defect, not bad luck.
    """
    _, _, drawn = draw_scenarios(paper_static(), "sign-corrected", 1500, seed=3)
    floor = 1e-4

    def uniform(name: str, spec: dict[str, float]) -> None:
        low, high = float(spec["low"]), float(spec["high"])
        assert len(drawn[name]) > 200, name
        assert _ks(drawn[name], stats.uniform(low, high - low).cdf) > floor, name

    uniform("constraint.size", DISTRIBUTION["constraint"]["size"])
    uniform("constraint.phase", DISTRIBUTION["constraint"]["breathing_phase"])
    uniform("initial_velocity", DISTRIBUTION["initial_velocity"])
    uniform("initial_position.anywhere", DISTRIBUTION["initial_position"]["anywhere"])
    uniform("theta_hat0.far", DISTRIBUTION["theta_hat0"]["far"])
    uniform("robot.masses", DISTRIBUTION["robot"]["masses"])
    uniform("reference.fill", DISTRIBUTION["reference"]["fill"])
    for gain in ("Kv", "Gamma", "Kz"):
        spec = DISTRIBUTION["gains"][gain]
        logs = np.log(drawn[f"gains.{gain}"])
        low, high = math.log(spec["low"]), math.log(spec["high"])
        assert _ks(list(logs), stats.uniform(low, high - low).cdf) > floor, gain
    for name, choices in (
        ("constraint", DISTRIBUTION["constraint"]["choices"]),
        ("theta_hat0", DISTRIBUTION["theta_hat0"]["choices"]),
        ("elbow", DISTRIBUTION["elbow"]["choices"]),
    ):
        picks = np.asarray(drawn[name], dtype=int)
        for k, p in enumerate(choices.values()):
            hits = int(np.sum(picks == k))
            assert stats.binomtest(hits, picks.size, p).pvalue > floor, (name, k)
    keeps = np.asarray(drawn["initial_velocity.keep"])
    assert stats.binomtest(int(keeps.sum()), keeps.size, 0.5).pvalue > floor


def test_the_built_scenarios_carry_the_stated_marginals(monkeypatch: pytest.MonkeyPatch) -> None:
    """The scenarios themselves, not the sampler's log of what it drew: for every number that
    no assumption conditions (velocities, masses, gains, estimates), the share kept at the
    base's value and the law of the others, as stated. A sampler that draws a velocity and
    builds the scenario without it fails."""
    base = paper_static()
    _built_marginals(base, draw_scenarios(base, "sign-corrected", 1500, seed=4)[0])
    real = iid.propose

    def forgetful(base: Scenario, law: str, draw: Any) -> Scenario:
        return real(base, law, draw).replace(initial_velocity=base.initial_velocity)

    monkeypatch.setattr(iid, "propose", forgetful)
    with pytest.raises(AssertionError, match="velocity"):
        _built_marginals(base, draw_scenarios(base, "sign-corrected", 1500, seed=4)[0])


def _built_marginals(base: Scenario, scenarios: list[Scenario]) -> None:
    floor = 1e-4

    def check(values: np.ndarray, kept: np.ndarray, keep: float, cdf: object, name: str) -> None:
        assert stats.binomtest(int(kept.sum()), kept.size, keep).pvalue > floor, name
        assert _ks(list(values[~kept].ravel()), cdf) > floor, name

    velocity = np.array([s.initial_velocity for s in scenarios])
    spec = DISTRIBUTION["initial_velocity"]
    uniform = stats.uniform(spec["low"], spec["high"] - spec["low"]).cdf
    check(velocity, np.all(velocity == base.initial_velocity, axis=1), 0.5, uniform, "velocity")
    masses = np.array([(s.robot.m1, s.robot.m2) for s in scenarios])
    spec = DISTRIBUTION["robot"]["masses"]
    uniform = stats.uniform(spec["low"], spec["high"] - spec["low"]).cdf
    kept = np.all(masses == (base.robot.m1, base.robot.m2), axis=1)
    check(masses, kept, spec["keep"], uniform, "masses")
    for gain in ("Gamma", "Kv", "Kz"):
        spec = DISTRIBUTION["gains"][gain]
        values = np.log(np.array([getattr(s.gains, gain) for s in scenarios]))
        low, high = math.log(spec["low"]), math.log(spec["high"])
        kept = np.all(values == np.log(getattr(base.gains, gain)), axis=1)
        check(values, kept, DISTRIBUTION["gains"]["keep"], stats.uniform(low, high - low).cdf, gain)
    ratio = np.array([np.divide(s.theta_hat0, s.robot.theta) for s in scenarios])
    spec = DISTRIBUTION["theta_hat0"]
    near, far = spec["near"], spec["far"]

    def mixture(x: np.ndarray) -> np.ndarray:
        out: np.ndarray = 0.5 * stats.uniform(near["low"], near["high"] - near["low"]).cdf(x)
        return out + 0.5 * stats.uniform(far["low"], far["high"] - far["low"]).cdf(x)

    kept = np.all(np.array([s.theta_hat0 for s in scenarios]) == base.theta_hat0, axis=1)
    check(ratio, kept, spec["choices"]["base"], mixture, "theta_hat0")


def test_the_state_sampler_draws_its_stated_marginals() -> None:
    """The one state per draw of the state properties: Kolmogorov-Smirnov per continuous
    number, binomial tests per choice, as for the scenarios; and the states it builds put
    ``xi`` where the bands say (a zero band at ``z = 0``, the barrier band beyond 0.98)."""
    scenarios, _, _ = draw_scenarios(paper_static(), "sign-corrected", 1200, seed=5)
    states, drawn = draw_states(scenarios, seed=5)
    floor = 1e-4
    for name, spec in (
        ("state.t", STATE_DISTRIBUTION["t"]),
        ("state.band_magnitude", STATE_DISTRIBUTION["band_magnitude"]),
        ("state.rate", STATE_DISTRIBUTION["rate"]),
        ("state.estimate", STATE_DISTRIBUTION["estimate"]),
    ):
        low, high = float(spec["low"]), float(spec["high"])
        assert _ks(drawn[name], stats.uniform(low, high - low).cdf) > floor, name
    for name, choices in (
        ("state.xi_band", STATE_DISTRIBUTION["xi_band"]["choices"]),
        ("state.band_sign", STATE_DISTRIBUTION["band_sign"]["choices"]),
    ):
        picks = np.asarray(drawn[name], dtype=int)
        assert picks.size == 2 * len(scenarios), name
        for k, p in enumerate(choices.values()):
            assert stats.binomtest(int(np.sum(picks == k)), picks.size, p).pvalue > floor, name
    near = np.asarray(drawn["state.near_v"])
    assert stats.binomtest(int(near.sum()), near.size, 0.5).pvalue > floor
    bands = np.asarray(drawn["state.xi_band"], dtype=int).reshape(-1, 2)
    signals = [properties.state_signals(s, st) for s, st in zip(scenarios, states, strict=True)]
    xi = np.array([[found["xi1"][0], found["xi2"][0]] for found in signals])
    names = list(STATE_DISTRIBUTION["xi_band"]["choices"])
    assert np.all(np.abs(xi[bands == names.index("zero")]) < 1e-9)
    assert np.all(np.abs(xi[bands == names.index("near the barrier")]) > 0.98 - 1e-9)
    assert np.all(np.abs(xi) < 1.0)


def test_state_draws_leave_the_scenario_draws_unchanged() -> None:
    """The states come from a stream of their own: judging the state properties too does not
    change which scenarios the trace properties' figures are about."""
    base = paper_static(horizon=1.0)
    alone = run_iid(base, "sign-corrected", 4, seed=6, names=("bounded",))
    both = run_iid(base, "sign-corrected", 4, seed=6, names=("bounded", "alpha_c1"))
    assert alone.scenarios == both.scenarios
    assert both.properties["alpha_c1"].n == 4 and "alpha_c1" not in alone.properties


def _planted_on_the_first_iid_draw(
    monkeypatch: pytest.MonkeyPatch, out: Path, name: str
) -> tuple[CheckSummary, CheckSummary]:
    """Checks of ``name`` alone without and with an i.i.d. phase of 4 draws, the first draw's
    verdict on ``name`` planted as violated (only inside the phase: no search example shows
    it). The property's check (trace or state) is patched where the phase calls it."""
    checker = "check_states" if name in catalog.STATE_PROPERTIES else "check_trace"
    real_check, real_run = getattr(properties, checker), iid.run_iid
    inside: list[int] = []

    def plant(*args: Any, **kwargs: Any) -> dict[str, Verdict]:
        found: dict[str, Verdict] = real_check(*args, **kwargs)
        if inside and name in found:
            inside[0] += 1
            if inside[0] == 1:
                found[name] = Verdict(name, "violated", -0.5, 0.0, "planted")
        return found

    def phase(*args: Any, **kwargs: Any) -> iid.IidResult:
        inside.append(0)
        try:
            return real_run(*args, **kwargs)
        finally:
            inside.clear()

    monkeypatch.setattr(properties, checker, plant)
    monkeypatch.setattr(iid, "run_iid", phase)
    base = paper_static(law="sign-corrected", horizon=1.0)
    settings: dict[str, Any] = dict(
        scenario_name="paper-static", law="sign-corrected", examples=3, seed=0, out=out
    )
    clean = run_check(base, names=(name,), **settings)
    return clean, run_check(base, names=(name,), iid=4, **settings)


def test_a_state_violation_seen_only_by_the_iid_phase_is_re_checked_at_its_state(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A planted ``alpha_c1`` violation at the first i.i.d. state: the property is never
    ``holds``, and the re-check (other offsets, at that very state) finds no defect there."""
    clean, summary = _planted_on_the_first_iid_draw(monkeypatch, tmp_path, "alpha_c1")
    assert clean.properties["alpha_c1"].status == "holds"
    alpha = summary.properties["alpha_c1"]
    assert alpha.iid is not None and alpha.iid["violations"] == 1 and alpha.iid["n"] == 4
    assert alpha.status == "spurious-only" and len(alpha.checked) == 1
    recorded = json.loads((tmp_path / alpha.checked[0].json).read_text())
    assert len(recorded["states"]["t"]) == 1  # the i.i.d. draw's own state


def test_the_printed_law_breaks_a_proof_step_at_iid_states() -> None:
    """The state phase can fail: under (28) as printed, (32) fails at a share of the states."""
    result = run_iid(paper_static(), "paper", 60, seed=1, names=("proof_steps", "alpha_c1"))
    steps = result.properties["proof_steps"]
    assert steps.violations > 0 and result.properties["alpha_c1"].violations == 0
    # Counted per step too: (32) is the one the printed law breaks, (19) only restates V1.
    assert steps.steps is not None and steps.steps["(32)"]["violations"] == steps.violations
    assert steps.steps["(19)"] == {
        "n": 60,
        "violations": 0,
        "upper_95": clopper_pearson_upper(0, 60),
    }
    corrected = run_iid(paper_static(), "sign-corrected", 60, seed=1, names=("proof_steps",))
    assert corrected.properties["proof_steps"].violations == 0


def test_draws_are_valid_reproducible_and_around_the_base() -> None:
    first, _, _ = draw_scenarios(paper_dynamic(), "paper", 40, seed=7)
    again, _, _ = draw_scenarios(paper_dynamic(), "paper", 40, seed=7)
    other, _, _ = draw_scenarios(paper_dynamic(), "paper", 40, seed=8)
    assert first == again and first != other
    assert all(isinstance(s, Scenario) and s.law == "paper" for s in first)
    assert any(s.constraint == paper_dynamic().constraint for s in first)
    assert len(set(first)) == 40


def test_a_base_s_torque_limit_is_kept_or_scaled_and_an_unlimited_base_draws_nothing() -> None:
    """Around a limited base about half the draws keep its limit and the others scale each
    axis by a log-uniform factor in [1/2, 2]; around an unlimited base nothing is drawn for a
    limit (the stream, and so every draw, is the one it was without limits) and the summary
    states no limit distribution."""
    limited, _, drawn = draw_scenarios(paper_static(torque_limit=(5.0, 2.0)), "paper", 200, 3)
    kept = [s for s in limited if s.torque_limit == (5.0, 2.0)]
    assert 60 < len(kept) < 140  # binomial(200, 1/2): 5 sigma either side of 100
    for scenario in limited:
        assert scenario.torque_limit is not None
        assert all(
            0.5 * b <= v <= 2.0 * b for v, b in zip(scenario.torque_limit, (5.0, 2.0), strict=True)
        )
    factors = np.log(np.asarray(drawn["torque_limit"]))
    assert stats.kstest(factors, stats.uniform(math.log(0.5), math.log(4.0)).cdf).pvalue > 1e-3
    free, _, drawn_free = draw_scenarios(paper_static(), "paper", 50, 3)
    assert all(s.torque_limit is None for s in free)
    assert not any(name.startswith("torque_limit") for name in drawn_free)


def test_refusals_are_redrawn_and_counted(monkeypatch: pytest.MonkeyPatch) -> None:
    real = iid.propose
    calls = [0]

    def every_other(base: Scenario, law: str, draw: iid._Sampler) -> Scenario:
        calls[0] += 1
        if calls[0] % 2:
            return Scenario(initial_position=(0.2, 0.0))  # breaks (33): refused
        return real(base, law, draw)

    monkeypatch.setattr(iid, "propose", every_other)
    scenarios, refused, _ = draw_scenarios(paper_static(), "paper", 5, seed=0)
    assert len(scenarios) == 5 and refused == 5


def test_the_phase_counts_judged_inconclusive_and_untestable_apart() -> None:
    result = run_iid(paper_static(horizon=1.0), "sign-corrected", 6, seed=2)
    assert result.drawn == 6 and result.acceptance == 1.0 - result.refused / (6 + result.refused)
    for name, figure in result.properties.items():
        assert figure.n + figure.inconclusive + figure.not_testable == 6, name
    assert result.properties["convergence"].n == 0
    assert result.properties["convergence"].upper_95 is None
    barrier = result.properties["barrier"]
    assert barrier.upper_95 == clopper_pearson_upper(barrier.violations, barrier.n)
    document = result.to_json()
    assert document["distribution"] == DISTRIBUTION and document["drawn"] == 6


def test_a_violation_seen_only_by_the_iid_phase_is_never_holds(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A planted violation on the first i.i.d. draw, that no search example ever shows."""
    clean, summary = _planted_on_the_first_iid_draw(monkeypatch, tmp_path, "bounded")
    assert clean.properties["bounded"].status == "holds"
    bounded = summary.properties["bounded"]
    assert bounded.iid is not None and bounded.iid["violations"] == 1 and bounded.iid["n"] == 4
    assert bounded.violations == 1 and bounded.status != "holds"
    # Re-checked like any other violation: the real property holds there, so an artifact.
    assert bounded.status == "spurious-only" and len(bounded.checked) == 1
    document = summary.to_json()
    assert document["properties"]["bounded"]["iid"]["upper_95"] == pytest.approx(
        clopper_pearson_upper(1, 4)
    )
    assert document["iid"]["distribution"] == DISTRIBUTION
    assert document["coverage"]["iid"]["scenarios"] == 4


def test_check_iid_writes_the_figures_the_distribution_and_the_coverage(tmp_path: Path) -> None:
    import json

    from verification.cli import main

    argv = ["check", "--law", "sign-corrected", "--examples", "2", "--horizon", "1"]
    argv += ["--properties", "bounded,alpha_c1", "--iid", "3", "--out", str(tmp_path)]
    assert main(argv) == 0
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["properties"]["bounded"]["iid"]["n"] == 3
    assert summary["properties"]["alpha_c1"]["iid"]["n"] == 3  # at one state per draw
    assert summary["iid"]["state_distribution"] == iid.STATE_DISTRIBUTION
    states = summary["coverage"]["iid_states"]
    assert states["states"] == 3 and states["numbers"]["xi[0]"]["count"] == 3
    assert summary["coverage"]["search_states"]["states"] >= 4  # 4 states per search example
    assert summary["iid"]["drawn"] == 3 and summary["iid"]["distribution"] == DISTRIBUTION
    import hypothesis

    assert summary["versions"]["hypothesis"] == hypothesis.__version__
    assert summary["coverage"]["search"]["scenarios"] >= 2
    assert main([*argv[:-4], "--iid", "-2", "--out", str(tmp_path)]) == 2


@pytest.mark.parametrize("design", ["constant-barrier", "quadratic"])
def test_draws_run_the_base_design_from_its_own_start_box(design: str) -> None:
    """A campaign cell of another design draws scenarios of that design, started inside the
    box its own condition admits; a property it makes no claim of is never judged."""
    from controller.designs import DESIGNS

    xd0 = paper_static().reference.sample(0.0).xd
    base = paper_static(design=design, initial_position=(float(xd0[0]), float(xd0[1])))
    drawn, _, _ = draw_scenarios(base, "sign-corrected", 40, seed=4)
    assert {s.design for s in drawn} == {design}
    for scenario in drawn:
        centre, half = DESIGNS[design].start_box(scenario)
        assert np.all(np.abs(np.asarray(scenario.initial_position) - centre) < half)
    result = run_iid(base.replace(horizon=2.0), "sign-corrected", 5, seed=4)
    barrier = result.properties["barrier"]
    if design == "quadratic":
        assert barrier.not_applicable == 5 and barrier.n == 0 and barrier.upper_95 is None
    else:
        assert barrier.not_applicable == 0
