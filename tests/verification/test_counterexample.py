"""Scenario JSON round-trips exactly; files are written atomically; confirmation re-checks."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from helpers import CORPUS
from hypothesis import given

from controller import Gains, Scenario, paper_dynamic, paper_static
from verification import Trace, properties
from verification.catalog import COUPLING_CAP
from verification.fastpath import DEFECT_CODES, MUTANTS
from verification.files import write_atomic
from verification.properties import Verdict, approach
from verification.rechecks import (
    KINDS,
    NEAR_STATES,
    check_faithful,
    confirm,
    field_mismatch,
    near_states,
    scenario_from_json,
    scenario_to_json,
    violation_kind,
)
from verification.scenarios import scenarios


@given(scenarios(paper_dynamic()))
def test_scenario_json_round_trip_is_exact(scenario) -> None:
    text = json.dumps(scenario_to_json(scenario))
    assert scenario_from_json(json.loads(text)) == scenario


def test_a_torque_limit_is_described_and_no_limit_is_absent() -> None:
    """No limit writes no key, so every description (and hash) made before the field is the
    same; a limit round-trips."""
    assert "torque_limit" not in scenario_to_json(paper_static())
    limited = paper_static(torque_limit=(5.0, 2.5))
    described = json.loads(json.dumps(scenario_to_json(limited)))
    assert described["torque_limit"] == [5.0, 2.5]
    assert scenario_from_json(described) == limited


def test_write_atomic_replaces_whole_files(tmp_path: Path) -> None:
    target = tmp_path / "a" / "b.json"
    write_atomic(target, b"first")
    write_atomic(target, b"second")
    assert target.read_bytes() == b"second"
    assert [p.name for p in target.parent.iterdir()] == ["b.json"]


def test_confirmation_on_the_reference_path() -> None:
    confirmation, trace = confirm(
        paper_static(gains=Gains(Kv=(1e-3, 1e-3)), horizon=4.0), "barrier"
    )
    assert confirmation.confirmed and "DOP853" in confirmation.method
    assert trace is not None and trace.rtol == 1e-10
    holding, _ = confirm(paper_static(law="sign-corrected", horizon=4.0), "barrier")
    assert not holding.confirmed


#: A corrected-law run that comes within 1e-12 of the barrier: theta_hat(0) = (theta_1,
#: -theta_2) with Gamma = 0.01 gives V2(0) = 204, and the start at 0.999 kc_2 with the velocity
#: along the edge drives xi to within 7e-13 of 1 at t = 0.92 s.
APPROACH = {
    "robot": {"m1": 1.5, "m2": 1.0, "l1": 0.3, "l2": 0.3, "base": [0.0, -0.35]},
    "theta_hat0": [1.5, -1.0],
    "initial_position": [0.13270046775299787, 0.09307421581618258],
    "initial_velocity": [-0.865697009638696, 1e-08],
    "elbow": -1,
    "constraint": {"type": "StaticBox", "half_width": [0.14744496416999764, 0.09316738319938196]},
    "reference": {
        "type": "Lissajous",
        "amplitude": [0.0074276225612318015, 0.04295028394229375],
        "rate": [0.3507579502162552, 0.3507579502162552],
        "phase": [-0.2153447237179833, 0.0],
        "center": [0.0, 0.0015703839848019388],
    },
    "gains": {"lam": 1.0, "Gamma": [0.01, 0.01], "Kv": [1.0, 1.0], "Kz": [4.0, 4.0]},
    "law": "sign-corrected",
    "horizon": 30.0,
}


def test_an_approach_the_joint_angles_cannot_follow_is_decided_in_the_gap_coordinates() -> None:
    """In the joint angles DOP853 at rtol 1e-10 stops at the barrier (the approach is closer
    than q resolves it); in the gap coordinates the same equations are integrated through the
    bounce, and the fast path's stop is shown an artifact with the run's own margin."""
    from verification import simulate

    scenario = scenario_from_json(APPROACH)
    joint = simulate(scenario, method="DOP853", rtol=1e-10, atol=1e-12, compiled_rhs=True)
    assert joint.status.outcome.value == "barrier reached"
    found, trace = confirm(scenario, "barrier")
    assert found.outcome == "spurious" and 0 < found.margin < 1e-11, found
    assert trace is not None and trace.status.completed and np.isfinite(trace.u).all()
    assert found.margin == float(np.min(trace.gap))


#: A bounce deeper than the gap coordinates follow: 3000 m/s outward from 1 mm inside the box
#: (V2(0) = 6.0e6) takes |u| past max_state = 1e6, i.e. 1 - |xi| below e^-2e6, at an energy
#: that allows it.
DEEP = paper_static(
    law="sign-corrected", initial_position=(0.149, 0.0), initial_velocity=(3000.0, 0.0), horizon=1.0
)


def test_an_approach_deeper_than_the_coordinates_follow_is_unresolvable_never_excused() -> None:
    """The outcome rests on what the run showed (it stopped with no energy growing), never on
    the theorem's bound: no V2(0), no floor of 1 - xi^2 in the reason."""
    found, trace = confirm(DEEP, "barrier")
    assert found.outcome == "unresolvable" and not found.confirmed, found
    assert trace is not None and trace.status.outcome.value == "barrier reached"
    assert np.nanmax(np.abs(trace.u)) > 1e6
    assert "neither the energy V2 nor an estimate growing" in found.detail
    assert "V2(0)" not in found.detail and "xi^2 >=" not in found.detail
    for name in ("region", "lyapunov", "bounded"):
        other, _ = confirm(DEEP, name)
        assert other.outcome != "unresolvable", (name, other)


#: Loops whose barrier force does finite work, from 1.5 mm inside the box moving outward: the
#: coupling clipped at 30 1/m or saturated smoothly (the fast path's mutants), and designs
#: whose shape has a bounded slope (E = 0.01 xi^2 + xi^24) or an integrable one (E = 0.01 xi^2
#: + 1 - sqrt(1 - xi^24)), the same in controller/ and on the fast path, at 2 m/s, more than
#: their barriers of height 1.01 can stop.
def _outward(law: str, design: str, speed: float) -> Scenario:
    """1.5 mm inside the box, moving outward at ``speed`` m/s."""
    return paper_static(
        law=law,
        design=design,
        initial_position=(0.1485, 0.0),
        initial_velocity=(speed, 0.0),
        horizon=0.1,
    )


CROSSING = {
    "clipped": _outward("mutant-coupling-capped", "tv-asymmetric-blf", 1.0),
    "saturated": _outward("mutant-coupling-saturated", "tv-asymmetric-blf", 1.0),
    "steep-polynomial": _outward("sign-corrected", "mutant-steep-polynomial", 2.0),
    # unbounded at the barrier, like (1 - |xi|)^(-1/2), but of finite work
    "integrable-barrier": _outward("sign-corrected", "mutant-integrable-barrier", 2.0),
}


@pytest.mark.parametrize("scenario", CROSSING.values(), ids=CROSSING.keys())
def test_a_barrier_that_can_be_crossed_is_a_confirmed_crossing(scenario: Scenario) -> None:
    """A force of finite work cannot stop the arm in the distance left: the re-check stops at
    the barrier, and the work the field can do over the rest of the way shows the solution
    reaching it. Confirmed, never excused as unresolvable, whether or not an energy grew."""
    found, trace = confirm(scenario, "barrier")
    assert found.confirmed, found
    assert "the approach reaches the barrier" in found.detail, found.detail
    assert trace is not None and trace.status.outcome.value == "barrier reached"
    decided = approach.decide(trace)
    assert decided is not None and decided.reaches, decided
    assert decided.speed > 0.5 and decided.log_work < math.log(approach.SPEED_SHARE), decided
    kind, happened = violation_kind(trace, properties.barrier(trace), found.outcome)
    assert kind == "reaches the barrier" and "closing at" in happened, happened


def test_the_log_barriers_push_back_is_unbounded_so_no_approach_is_called_a_crossing() -> None:
    """The printed design's coupling grows like 1 / (1 - xi^2): along an approach the field's
    push back passes the double range, and the argument bounds nothing (the 3000 m/s approach
    of DEEP, which the log barrier turns, stays unresolvable above)."""
    _, trace = confirm(DEEP, "barrier")
    assert trace is not None
    decided = approach.decide(trace)
    assert decided is not None and not decided.reaches
    assert "as fast as 1 / d or faster" in decided.detail and decided.log_work == math.inf


@pytest.mark.parametrize(
    ("integrand", "integral"),
    [
        (lambda d: 3.0 + 0 * d, lambda d: 3.0 * d),  # bounded
        (lambda d: d**-0.5, lambda d: 2.0 * np.sqrt(d)),  # integrable, unbounded
        (lambda d: 0 * d, lambda d: 0 * d),  # no push back
        # a push back that vanishes deep down (the field pulls toward the barrier there)
        (lambda d: np.where(d > 1e-310, 3.0, 0.0), lambda d: 3.0 * (d - 1e-310)),
    ],
    ids=["bounded", "inverse-square-root", "zero", "vanishing"],
)
def test_the_work_bound_holds_the_integral_and_is_close_to_it(integrand, integral) -> None:
    """On the profile's depths from 1e-300 m: the bound is at least the integral from 0 (the
    analytic one), and no more than ten times it."""
    log_depth = math.log(1e-300) - 2.0 * approach.OFFSETS
    log_bound = approach._log_integral(log_depth, integrand(np.exp(log_depth)))
    exact = float(integral(1e-300))
    if exact == 0.0:
        assert log_bound == -math.inf
        return
    assert math.log(exact) <= log_bound <= math.log(10.0 * exact), (log_bound, math.log(exact))


def test_a_push_back_as_steep_as_one_over_the_distance_has_no_bound() -> None:
    """A log barrier's: its work diverges at the barrier, and so does the bound."""
    log_depth = math.log(1e-300) - 2.0 * approach.OFFSETS
    assert approach._log_integral(log_depth, np.exp(-log_depth)) == math.inf
    assert approach._log_integral(log_depth, np.exp(-1.2 * log_depth)) == math.inf


def test_state_properties_are_rechecked_with_another_step_not_the_same_differences() -> None:
    """Re-running the identical finite differences would confirm any artifact."""
    from verification import properties
    from verification.properties import STATE_RECHECK
    from verification.scenarios import SampledStates

    assert STATE_RECHECK["alpha_c1"][1] != properties.C1_OFFSET
    assert STATE_RECHECK["proof_steps"][1] != properties.FD_STEP
    scenario = paper_static(law="mutant-damping-one-sided")
    t = np.array([1.0, 7.0])
    x = scenario.signals_at(t)[0].xd + np.array([[0.001, 0.0], [0.0, -0.001]])
    q = scenario.robot.inverse_kinematics(x, 1)
    states = SampledStates(t, np.column_stack((q, np.zeros((2, 2)), np.ones((2, 2)))))
    found, _ = confirm(scenario, "alpha_c1", states)
    assert found.confirmed and "offset 0.0001" in found.method


def test_a_horizon_shorter_than_the_step_floor_completes() -> None:
    from verification import simulate

    trace = simulate(paper_static(horizon=1e-15))
    assert trace.status.completed and trace.t[-1] == 1e-15


def _states_of(trace: Trace) -> tuple[np.ndarray, np.ndarray]:
    return np.asarray(trace.t), np.column_stack((trace.q, trace.qdot, trace.theta_hat))


@pytest.mark.parametrize(
    "scenario",
    [
        paper_static(law="sign-corrected", horizon=8.0),
        paper_dynamic(law="paper", horizon=8.0),
        # into the barrier: the field grows like 1 / (1 - xi^2) and its rounding with it
        paper_static(gains=Gains(Kv=(1e-3, 1e-3)), horizon=4.0),
        paper_static(initial_position=(0.135, 0.135), elbow=-1, horizon=2.0),
    ],
    ids=["static-corrected", "dynamic-printed", "static-into-the-barrier", "static-corner"],
)
def test_field_mismatch_is_rounding_for_the_same_equations_and_large_for_others(
    scenario: Scenario, monkeypatch: pytest.MonkeyPatch
) -> None:
    """controller/ and the kernel compute one field, within its rounding bound, at every state
    of a tight run (barrier approaches included); every planted defect of the kernel, even the
    smallest (a term of alpha_dot, the Coriolis entries of the regressor), exceeds it 1e10-fold."""
    _, trace = confirm(scenario, "barrier")
    assert trace is not None
    share, compared, skipped, in_balls = field_mismatch(trace)
    # Only states closer to the barrier than the joint angles resolve go uncompared in double
    # precision; up to NEAR_STATES of them are compared in ball arithmetic instead.
    near = int(np.sum(np.min(trace.gap, axis=1) < 1e-10))
    assert compared > 100 and skipped <= 2 * near, (skipped, near)
    assert in_balls <= NEAR_STATES and (in_balls > 0) == bool(near_states(trace)[0].size)
    assert share <= 1.0, share
    capped = np.max(np.abs(trace.g), where=np.isfinite(trace.g), initial=0) > COUPLING_CAP
    for mutant in MUTANTS:
        if mutant.name == "coupling-capped" and not capped:
            continue  # the same field wherever |g| stays below the cap
        # Planted in the kernel alone, as a harness defect is: by the law's name.
        with monkeypatch.context() as planted:
            planted.setitem(DEFECT_CODES, scenario.law, mutant.code)
            assert field_mismatch(trace)[0] > 1e10, mutant.name


def test_faithfulness_is_answered_along_the_confirming_run() -> None:
    """Where the fields agree, controller/'s own signals decide, without a second run."""
    scenario = paper_static(gains=Gains(Kv=(1e-3, 1e-3)), horizon=4.0)
    confirmation, trace = confirm(scenario, "barrier")
    faithful = check_faithful(scenario, "barrier", confirmation, trace)
    assert faithful.verdict == "agrees" and "along the DOP853 re-check" in faithful.method
    assert "controller/'s own signals: confirmed" in faithful.detail
    full = check_faithful(scenario, "barrier", confirmation, trace, independent=True)
    assert full.verdict == "agrees" and "controller rhs" in full.method
    # controller/'s own run stops at the barrier here: the verdict and its words agree.
    assert full.detail.startswith("controller/'s own run stops at the barrier too"), full.detail
    assert "does not contradict the fast path" in full.detail


def test_each_kind_of_violation_is_named_for_what_the_run_did() -> None:
    """Blow-up into the barrier, a crossing of the region, the start itself, and an approach
    that could not be decided (never called a blow-up)."""
    into = paper_static(gains=Gains(Kv=(1e-3, 1e-3)), horizon=4.0)
    confirmation, trace = confirm(into, "barrier")
    assert trace is not None
    verdict = properties.barrier(trace)
    kind, happened = violation_kind(trace, verdict, confirmation.outcome)
    assert kind == "finite-time blow-up" and "V2 " in happened and "theta_hat_" in happened
    # Each listed signal reads with its sign, as the trace (and the recording's table) hold it.
    for i in (0, 1):
        end = float(trace.theta_hat[-1, i])
        if f"theta_hat_{i + 1} [kg]" in happened:
            listed = happened.split(f"theta_hat_{i + 1} [kg] ")[1].split(" -> ")[1]
            assert float(listed.split(",")[0]) == pytest.approx(end, rel=1e-2), happened
    kind, happened = violation_kind(trace, verdict, "unresolvable")
    assert kind == "reached within round-off" and "closer than its coordinates" in happened
    exit_ = scenario_from_json(
        json.loads((CORPUS / "paper-dynamic-sign-corrected-region.json").read_text())["scenario"]
    )
    _, crossing = confirm(exit_, "region")
    assert crossing is not None
    region = properties.region(crossing)
    assert region.violated
    assert violation_kind(crossing, region, "confirmed")[0] == "crossed"
    at_start = Verdict("region", "violated", -0.01, 0.0, "planted at t = 0")
    assert violation_kind(crossing, at_start, "confirmed")[0] == "at the initial condition"
    assert violation_kind(None, at_start, "confirmed")[0] == ""
    # A re-check that does not violate the property names no kind.
    holding = Verdict("region", "inconclusive", 1.5e-10, 0.5, "the re-check ran out")
    kind, happened = violation_kind(crossing, holding, "inconclusive")
    assert kind == "" and "does not show the violation (inconclusive" in happened
    # Every kind KINDS documents is what some run does: these, a crossing of a barrier whose
    # force does finite work, and an STL requirement's (tests/verification/test_stl.py).
    _, capped = confirm(CROSSING["clipped"], "barrier")
    assert capped is not None
    named = {
        violation_kind(trace, verdict, confirmation.outcome)[0],
        violation_kind(trace, verdict, "unresolvable")[0],
        violation_kind(crossing, region, "confirmed")[0],
        violation_kind(crossing, at_start, "confirmed")[0],
        violation_kind(capped, properties.barrier(capped), "confirmed")[0],
    }
    assert set(KINDS) == named | {"negative robustness"}, set(KINDS) ^ named


def test_a_state_property_violation_is_re_evaluated_on_controller() -> None:
    """The printed law's violation of (32) at its committed states is one of controller/ too;
    a kernel-only defect's violation of (31) is not: the two implementations disagree."""
    from verification.fastpath import HARNESS_DEFECTS
    from verification.rechecks import Confirmation
    from verification.scenarios import SampledStates

    record = json.loads((CORPUS / "paper-static-paper-proof-steps.json").read_text())
    scenario = scenario_from_json(record["scenario"])
    states = SampledStates(np.asarray(record["states"]["t"]), np.asarray(record["states"]["y"]))
    confirmed = Confirmation("confirmed", -1.0, float("nan"), "planted", "")
    faithful = check_faithful(scenario, "proof_steps", confirmed, states=states)
    assert faithful.verdict == "agrees" and "controller/" in faithful.method, faithful
    shape = next(d for d in HARNESS_DEFECTS if d.name == "coupling-shape")
    corrected = scenario.replace(law="sign-corrected")
    t = np.array([0.5, 3.0, 7.0])
    reference, limits = corrected.signals_at(t)
    x = reference.xd + 0.6 * (limits.kc - reference.xd)  # xi = 0.6 on both axes
    q = corrected.robot.inverse_kinematics(x, corrected.elbow)
    states = SampledStates(t, np.column_stack((q, np.full((3, 2), 0.3), np.ones((3, 2)))))
    planted = corrected.replace(law=shape.planted_law)
    assert properties.check_states(planted, states, ("proof_steps",))["proof_steps"].violated
    faithful = check_faithful(planted, "proof_steps", confirmed, states=states)
    assert faithful.verdict == "disagrees" and "controller/ holds" in faithful.detail, faithful


def test_the_rounding_bound_covers_either_side_of_the_kink() -> None:
    """At z_1 = 0 with k_b = 0.0066 m and k_a = 0.093 m (a reference near the edge) the slope
    of g jumps 200-fold, and z = x - xd rounds to either side: controller/ and the kernel
    stay within the bound at states a few ulps on each side (3.9 times past it when only the
    forward slope was taken)."""
    from controller import Circle, StaticBox
    from verification.rechecks import field_mismatch_at

    scenario = paper_static(
        law="sign-corrected",
        constraint=StaticBox(half_width=(0.049673164025949366, 0.13478460964937758)),
        reference=Circle(radius=0.040388957215933836, rate=-0.5475627080813028,
                         phase=-2.6213196156777236, center=(0.005758419241141569, 0.0)),
        gains=Gains(lam=3.7321743272115584),
    )  # fmt: skip
    t = np.full(13, 17.443815364301535)
    xd = scenario.signals_at(t)[0].xd
    x = xd + np.outer(np.arange(-6, 7) * 1e-17, [1.0, 1.0])
    q = scenario.robot.inverse_kinematics(x, scenario.elbow)
    rest = np.tile([-0.0873085845, 0.0663106565, 1.1503098, 0.0], (len(t), 1))
    share, compared, _ = field_mismatch_at(scenario, t, np.column_stack((q, rest)))
    assert compared == len(t) and share <= 1.0, share
