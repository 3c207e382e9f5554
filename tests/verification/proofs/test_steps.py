"""The proof's steps (19)-(32) proved under the corrected law, and (32) refuted under the printed
one at a certified counter-state that the harness's numerical check also finds violated."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from controller import SCENARIOS, Scenario, blf
from controller.designs import DESIGNS, TimeVaryingAsymmetricBarrier, designs
from verification.proofs import (
    NOT_PROVED,
    PROVED,
    REFUTED,
    STEPS,
    Proof,
    WrongBandSlope,
    prove_step,
)
from verification.properties import proof_margins
from verification.scenarios import SampledStates


def scenario(law: str) -> Scenario:
    return SCENARIOS["paper-static"].make(law=law)


@pytest.mark.parametrize("step", STEPS)
def test_each_step_is_proved_under_the_corrected_law(step: str) -> None:
    proof = prove_step(step, scenario("sign-corrected"))
    assert proof.status == PROVED, proof
    assert proof.seconds < 60 and proof.counterpoint is None


@pytest.mark.parametrize("name", [n for n in designs() if n in DESIGNS or n == "rational-blf"])
def test_the_steps_that_use_the_shape_are_proved_for_each_design(name: str) -> None:
    for step in ("(19)", "(22)", "(32)"):
        assert prove_step(step, scenario("sign-corrected"), designs()[name]).status == PROVED


def counter_state(proof: Proof) -> SampledStates:
    assert proof.counterpoint is not None
    at = {i.name: i.low for i in proof.counterpoint.where}
    names = ("q1", "q2", "qdot1", "qdot2", "theta_hat1", "theta_hat2")
    return SampledStates(np.array([at["t"]]), np.array([[at[n] for n in names]]))


def test_step_32_under_the_printed_law_is_refuted_where_the_numerical_check_fails() -> None:
    """A second derivation: the harness's check of (32) by finite differences along the flow
    finds the counter-state violated under the printed law, and not under the corrected one."""
    printed = scenario("paper")
    for step in STEPS[:-1]:
        assert prove_step(step, printed).status == PROVED  # these do not depend on the law
    proof = prove_step("(32)", printed)
    assert proof.status == REFUTED and proof.counterpoint is not None
    assert proof.counterpoint.claimed == "<= 0" and "2*psi11" in proof.detail
    states = counter_state(proof)
    assert proof_margins(printed, states)["(32)"][0] < 0
    assert proof_margins(scenario("sign-corrected"), states)["(32)"][0] >= 0


class DoubledSlope(TimeVaryingAsymmetricBarrier):
    """A design whose slope is twice dE/dxi: its coupling does not cancel (27)'s cross term."""

    name = "planted-doubled-slope"

    def shape_slope(self, xi: Any) -> Any:
        return 2.0 * super().shape_slope(xi)


def test_a_slope_that_is_not_the_derivative_fails_19_and_a_branch_in_it_is_not_proved() -> None:
    proof = prove_step("(19)", scenario("sign-corrected"), DoubledSlope())
    assert proof.status == REFUTED and "not identically 0" in proof.detail
    assert proof.counterpoint is not None and proof.counterpoint.claimed == "= 0"
    proof = prove_step("(22)", scenario("sign-corrected"), WrongBandSlope())
    assert proof.status == NOT_PROVED and "not one expression" in proof.detail


def test_a_step_it_does_not_know_or_a_torque_limit_is_refused() -> None:
    with pytest.raises(ValueError, match="unknown step"):
        prove_step("(30)", scenario("sign-corrected"))
    with pytest.raises(ValueError, match="cuts the torque"):
        prove_step("(32)", scenario("sign-corrected").replace(torque_limit=(10.0, 10.0)))


def test_an_alpha_that_jumps_at_z_0_is_refuted(monkeypatch: pytest.MonkeyPatch) -> None:
    """(20) is proved for the controller's alpha, and refuted for one with a step at z = 0."""
    assert prove_step("(20)", scenario("paper")).status == PROVED
    coded = blf.stabilising_function

    def jumping(z: Any, limits: Any, xd_dot: Any, gains: Any) -> Any:
        return coded(z, limits, xd_dot, gains) + np.where(z > 0, 0.0, 1e-3)

    monkeypatch.setattr(blf, "stabilising_function", jumping)
    proof = prove_step("(20)", scenario("paper"))
    assert proof.status == REFUTED and "jumps" in proof.detail
