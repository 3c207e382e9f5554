"""Each property holds on the controller that satisfies the proof and fails on broken ones."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given

import verification.fastpath
from controller import EllipseConstraint, Gains, Robot, paper_dynamic, paper_static
from verification import catalog, properties, simulate
from verification.properties import _closed_loop, _proof, kernel_alpha
from verification.scenarios import SampledStates, sampled_states, scenarios

HOLDING = tuple(p for p in catalog.TRACE_PROPERTIES if p != "region")


def states_of(scenario, count: int = 16, seed: int = 0) -> SampledStates:
    rng = np.random.default_rng(seed)
    t = rng.uniform(0, scenario.horizon, count)
    reference, limits = scenario.signals_at(t)
    fraction = rng.uniform(-0.95, 0.95, (count, 2))
    ka, kb = limits.kc + reference.xd, limits.kc - reference.xd
    x = reference.xd + np.where(fraction > 0, fraction * kb, fraction * ka)
    q = scenario.robot.inverse_kinematics(x, scenario.elbow)
    rest = np.column_stack((rng.normal(0, 1, (count, 2)), rng.uniform(-1, 4, (count, 2))))
    return SampledStates(t, np.column_stack((q, rest)))


def verdicts(scenario) -> dict:
    out = properties.check_trace(simulate(scenario))
    out.update(properties.check_states(scenario, states_of(scenario)))
    return out


@pytest.mark.parametrize("make", [paper_static, paper_dynamic], ids=["static", "dynamic"])
def test_everything_holds_for_the_corrected_law_on_the_paper_scenarios(make) -> None:
    for name, verdict in verdicts(make(law="sign-corrected")).items():
        if name == "convergence":
            assert verdict.status == "not testable" and "max|xi|" in verdict.detail
            continue
        assert verdict.status == "holds", (name, verdict)
        assert verdict.margin >= 0


@given(
    scenarios(paper_static(), "sign-corrected").flatmap(
        lambda s: sampled_states(s, kernel_alpha).map(lambda st: (s, st))
    )
)
def test_no_false_alarm_on_the_corrected_law(pair) -> None:
    scenario, states = pair
    found = properties.check_trace(simulate(scenario), HOLDING)
    found.update(properties.check_states(scenario, states))
    assert not [v for v in found.values() if v.violated], (scenario, found)


@pytest.mark.parametrize("make", [paper_static, paper_dynamic], ids=["static", "dynamic"])
def test_the_printed_law_breaks_the_proof(make) -> None:
    scenario = make()
    found = verdicts(scenario)
    for name in ("lyapunov", "bounded", "proof_steps"):
        assert found[name].violated, (name, found[name])
    # It breaks the bound (32), not the identities: (19) and (27) hold for any adaptation law.
    margins = properties.proof_margins(scenario, states_of(scenario))
    assert margins["(32)"].min() < 0
    for step in ("(19)", "(21)", "(22)", "(27)"):
        assert margins[step].min() >= 0, (step, margins[step])


@pytest.mark.parametrize("make", [paper_static, paper_dynamic], ids=["static", "dynamic"])
def test_lyapunov_catches_the_printed_law_with_slow_adaptation(make) -> None:
    """Gamma = 0.01, theta_hat(0) = 3 theta: V2 rises by ~4e-4 per step out of ~650.

    The tolerance is the error each step committed (not the larger one it was allowed), so
    the rise is seen; the corrected law on the same scenario holds.
    """
    slow = {"gains": Gains(Gamma=(0.01, 0.01)), "theta_hat0": (4.5, 3.0)}
    assert properties.lyapunov(simulate(make(**slow))).violated
    assert properties.lyapunov(simulate(make(law="sign-corrected", **slow))).status == "holds"


def test_21_is_checked_on_the_controller_as_run() -> None:
    """(21) through alpha as the kernel computes it: a controller without damping breaks it."""
    for law, broken in (("sign-corrected", False), ("mutant-damping-dropped", True)):
        scenario = paper_static(law=law)
        margin = properties.proof_margins(scenario, states_of(scenario, 64))["(21)"]
        assert (margin.min() < 0) == broken, (law, margin.min())


def test_a_diverged_run_holds_nothing() -> None:
    """A run that ended before the horizon cannot show a claim over [0, T]."""
    trace = simulate(paper_static(law="sign-corrected"), max_state=2.0)
    assert trace.status.outcome.value == "diverged"
    found = properties.check_trace(trace)
    assert found["bounded"].violated
    series = found["bounded"].series  # kept for the recording's margin view
    assert series is not None and len(series) == len(trace.t) and series[-1] <= -1.0
    for name in ("barrier", "constraint", "region", "lyapunov", "convergence"):
        assert found[name].status != "holds", (name, found[name])


def test_the_printed_law_reaches_the_barrier_with_a_small_kv() -> None:
    """A bounce at 2.6172 s, then the energy blows up into the barrier at 2.6285 s."""
    found = properties.check_trace(simulate(paper_static(gains=Gains(Kv=(1e-3, 1e-3)))))
    assert found["barrier"].violated and found["constraint"].violated
    assert found["barrier"].time == pytest.approx(2.6285, abs=1e-3)
    assert found["bounded"].violated


def test_a_start_outside_the_ellipse_is_not_a_region_violation_of_the_loop() -> None:
    """(33) admits x(0) in the corner of the box |x_i| < kc_i(0), outside the ellipse."""
    scenario = paper_dynamic(law="sign-corrected", initial_position=(0.19, 0.1))
    assert not EllipseConstraint().region_contains(np.array([0.19, 0.1]), 0.0)
    found = properties.check_trace(simulate(scenario))
    assert found["region"].status == "inconclusive" and "condition (33)" in found["region"].detail
    assert not found["constraint"].violated and not found["barrier"].violated


def test_the_admissible_starts_outside_the_ellipse_match_the_closed_form() -> None:
    """Box |x1| < a1, |x2| < h with h = kc_2(0); the ellipse covers 2 a1 b (u sqrt(1-u^2) +
    asin u) of it, u = h / b (the integral of the ellipse's chord over |x2| < h)."""
    scenario = paper_dynamic()
    box, outside = properties.admissible_outside_region(scenario)
    (a1, b), h = EllipseConstraint().semi_axes, scenario.signals_at(np.array([0.0]))[1].kc[0, 1]
    u = h / b
    inside = 2 * a1 * b * (u * np.sqrt(1 - u**2) + np.arcsin(u))
    assert box == pytest.approx(4 * a1 * h, rel=1e-12)
    # The lattice's boundary cells, ~2 / 801 of the box, bound its error.
    assert outside == pytest.approx(box - inside, abs=3 / 801 * box)
    assert properties.admissible_outside_region(paper_static())[1] == 0.0


#: Every mutant, and a property that must catch it on the paper's own static scenario.
KILLS = {
    "coupling-sign": "barrier",
    "coupling-dropped": "constraint",
    "barrier-side": "barrier",
    "damping-dropped": "proof_steps",
    "damping-one-sided": "alpha_c1",
    "alpha-dot-dropped": "proof_steps",
    "alpha-dot-term": "lyapunov",
    "regressor-coriolis": "lyapunov",
    "regressor-swap": "proof_steps",
    "kv-sign": "proof_steps",
    "cubic-sign": "proof_steps",
    "feedforward-dropped": "proof_steps",
    "adaptation-frozen": "lyapunov",
    "damping-rate-sign": "lyapunov",
    "damping-lambda-only": "proof_steps",
    "coupling-capped": "proof_steps",
    "coupling-saturated": "proof_steps",
}


def test_every_mutant_is_in_the_kill_table() -> None:
    assert set(KILLS) == {m.name for m in verification.fastpath.MUTANTS}


@pytest.mark.parametrize(("mutant", "caught_by"), KILLS.items())
def test_a_broken_controller_fails_its_property(mutant: str, caught_by: str) -> None:
    found = verdicts(paper_static(law=f"mutant-{mutant}"))
    assert found[caught_by].violated, found[caught_by]
    assert found[caught_by].margin < 0


def test_margins_are_series_over_every_accepted_step() -> None:
    trace = simulate(paper_static(law="sign-corrected", horizon=5.0))
    for name, verdict in properties.check_trace(trace).items():
        if name != "convergence":
            assert verdict.series is not None and len(verdict.series) == len(trace.t), name
            assert verdict.margin == pytest.approx(float(np.min(verdict.series))), name


def test_no_false_alarm_where_a_component_error_hides_from_its_estimate() -> None:
    """A converged loop (z ~ 1e-8) under large steps: theta_hat_2's true local error was 30
    times its embedded estimate, so V2 rose 7e-13 against a tolerance of 3.6e-13. The
    tolerance credits each component with its share of the step's error norm."""
    scenario = paper_static(
        law="sign-corrected",
        robot=Robot(m1=2.4028328966527686, m2=2.748837269426599, base=(0.0, -0.3655854954124339)),
        theta_hat0=(2.404209321689044, 2.733288903465249),
        initial_position=(0.10744807698040619, 0.0),
        gains=Gains(Gamma=(0.01, 3.0832343213134825), Kz=(6.29895993126636, 0.156715100140263)),
    )
    assert properties.lyapunov(simulate(scenario)).status == "holds"


@pytest.mark.parametrize("speed", [2.0, 5.0, 30.0])
def test_a_bounce_the_gap_coordinates_follow_breaks_no_claim_of_the_corrected_law(
    speed: float,
) -> None:
    """From 0.999 kc outward at 2, 5 and 30 m/s the corrected law bounces 1e-15, 1e-76 and below
    1e-308 from the barrier. Through it rho ~ 1 / (1 - xi^2) changes 13-fold in one step, which
    the trapezoid's error bound does not cover (a false lyapunov violation of 1 % of V2(0)), t
    stalls (a step of no duration) and g and tau pass the double range: none of it is a
    violation, and none a divergence."""
    scenario = paper_static(
        law="sign-corrected", initial_position=(0.14985, -0.1485), initial_velocity=(speed, -speed)
    )
    trace = simulate(scenario)
    assert trace.status.completed, trace.status
    assert np.isfinite(trace.u).any() and float(np.min(trace.gap)) < 1e-14
    with np.errstate(all="ignore"):
        found = properties.check_trace(trace, ("barrier", "constraint", "bounded", "lyapunov"))
    assert {v.status for v in found.values()} == {"holds"}, found


@pytest.mark.parametrize("make", [paper_static, paper_dynamic])
@pytest.mark.parametrize("design", ["tv-asymmetric-blf", "constant-barrier"])
def test_the_flow_rates_are_central_differences_of_each_stencil_point(make, design) -> None:
    """``_flow_rates`` evaluates the nine stencil points of every sample in one call; its rates
    are bit for bit the central differences of the signals evaluated point by point here, one
    offset at a time: ``alpha_dot``, ``V2_dot - V1_dot`` everywhere, ``V1_dot`` where every
    point keeps the side of ``z_i = 0`` (elsewhere the stencil is one-sided), on the kernel
    and on ``controller/``, under both laws."""
    from controller.designs import design_of

    for law in ("sign-corrected", "paper"):
        scenario = make(law=law)
        if design != "tv-asymmetric-blf":
            xd = scenario.reference.sample(np.array([0.0])).xd[0]
            scenario = scenario.replace(design=design, initial_position=(xd[0], xd[1]))
        states = states_of(scenario, 8, seed=3)
        h = properties.FD_STEP
        for implementation in (properties.KERNEL, properties.CONTROLLER):
            field = implementation.field(scenario, states.t, states.y)
            rates, _ = _proof._flow_rates(scenario, states, field, h, implementation)
            point = {
                k: implementation.signals(scenario, states.t + k * h, states.y + k * h * field)
                for k in range(-4, 5)
            }
            alpha = np.column_stack(
                [(point[1][f"alpha{a}"] - point[-1][f"alpha{a}"]) / (2 * h) for a in "12"]
            )
            np.testing.assert_array_equal(rates["alpha"], alpha)
            rest = ((point[1]["V2"] - point[1]["V1"]) - (point[-1]["V2"] - point[-1]["V1"])) / (
                2 * h
            )
            np.testing.assert_array_equal(
                rates["V2"] - rates["V1"], (rates["V1"] + rest) - rates["V1"]
            )
            shape = design_of(scenario).shape
            v1 = np.zeros(len(states.t))
            kept = np.ones(len(states.t), bool)
            for a in "12":
                v1 += (shape(point[1][f"xi{a}"]) - shape(point[-1][f"xi{a}"])) / (2 * h)
                sides = [point[k][f"z{a}"] > 0 for k in point]
                kept &= np.all([side == sides[0] for side in sides], axis=0)
            assert kept.any(), "no sample keeps its side: the central stencil is not compared"
            np.testing.assert_array_equal(rates["V1"][kept], v1[kept])


def test_the_proofs_margins_are_remembered_only_for_the_same_inputs() -> None:
    """A draw's margins asked for twice are computed once; states of other values, a state
    object equal in value but new, or another step each get their own."""
    scenario = paper_static(law="sign-corrected")
    states = states_of(scenario, 6, seed=1)
    first = properties.proof_margins(scenario, states)
    assert _proof._margins(scenario, states, properties.FD_STEP, properties.KERNEL) is (
        _proof._margins(scenario, states, properties.FD_STEP, properties.KERNEL)
    )
    moved = SampledStates(states.t, states.y + 1e-3)
    other = properties.proof_margins(scenario, moved)
    assert any(not np.array_equal(first[s], other[s]) for s in first)
    again = properties.proof_margins(scenario, SampledStates(states.t.copy(), states.y.copy()))
    for step, margin in first.items():
        np.testing.assert_array_equal(margin, again[step])
    coarser = properties.proof_margins(scenario, states, step=10 * properties.FD_STEP)
    assert any(not np.array_equal(first[s], coarser[s]) for s in first)


def test_the_moved_states_are_each_positions_own() -> None:
    """``_moved`` (one inverse kinematics and one call for every position ``alpha_c1`` and the
    coupling check move the end-effector to) gives, for each position, the signals of moving
    it there alone, on the kernel and on ``controller/``."""
    scenario = paper_dynamic(law="sign-corrected")
    states = states_of(scenario, 5, seed=4)
    x = properties.state_signals(scenario, states)
    centre = np.column_stack((x["x1"], x["x2"]))
    positions = [centre + shift for shift in ([1e-3, 0.0], [0.0, -2e-3], [-1e-3, 1e-3])]
    for implementation in (properties.KERNEL, properties.CONTROLLER):
        together = _closed_loop._moved(scenario, states, positions, implementation)
        for position, rows in zip(positions, together, strict=True):
            q = scenario.robot.inverse_kinematics(position, scenario.elbow)
            alone = implementation.signals(
                scenario, states.t, np.column_stack((q, states.y[:, 2:]))
            )
            assert rows.keys() == alone.keys()
            for name in alone:
                np.testing.assert_array_equal(rows[name], alone[name], err_msg=name)
