"""Properties 1-3 proved on the paper's plant, and refuted on planted false ones."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from flint import arb

from controller import SCENARIOS, Robot
from controller.robot import matvec
from verification.proofs import (
    CENTRED_ARM,
    EIGENVALUE_TOLERANCE,
    NOT_PROVED,
    PROVED,
    REFUTED,
    SINGULAR_WORKSPACE,
    Proof,
    WrongRegressor,
    objects,
    precision,
    prove_inertia,
    prove_property_1,
    prove_property_2,
    prove_property_3,
)
from verification.properties import property_1, property_2, property_3, random_workspace, workspace


def arb_robot(robot: Robot) -> Robot:
    """``robot`` with exact ball parameters, built here rather than by the proofs' own helper."""
    fields: dict[str, object] = {
        name: arb(float(getattr(robot, name))) for name in ("m1", "m2", "l1", "l2")
    }
    fields["base"] = tuple(arb(float(b)) for b in robot.base)
    return dataclasses.replace(robot, **fields)


def point_of(proof: Proof) -> dict[str, float]:
    assert proof.counterpoint is not None
    return {i.name: i.low for i in proof.counterpoint.where if i.low == i.high}


@pytest.mark.parametrize("name", sorted(SCENARIOS))
def test_property_1_is_proved_on_each_paper_workspace(name: str) -> None:
    scenario = SCENARIOS[name].make()
    proof = prove_property_1(scenario)
    assert proof.status == PROVED, proof
    assert proof.seconds < 60 and proof.boxes > 1 and proof.bound is not None
    bound = scenario.constraint.bound()
    assert [(i.low, i.high) for i in proof.region] == [(-c, c) for c in bound]


@pytest.mark.parametrize("name", sorted(SCENARIOS))
def test_the_proved_least_eigenvalue_bound_holds_on_draws_and_is_tight(name: str) -> None:
    """A second derivation: numpy's eigvalsh of controller/'s Mx at 10,000 draws of the
    workspace lies above the proved bound, and the bound is within the tolerance of them."""
    scenario = SCENARIOS[name].make()
    bound = prove_property_1(scenario).bound
    space = random_workspace(scenario, n=10_000, seed=11)
    least = np.linalg.eigvalsh(scenario.robot.task_inertia(space.q))[:, 0]
    assert bound is not None and bound <= least.min()
    assert bound >= (1 - EIGENVALUE_TOLERANCE) * least.min() * (1 - 1e-9)


def test_a_workspace_holding_a_singular_configuration_is_refuted_at_it() -> None:
    proof = prove_inertia(CENTRED_ARM, SINGULAR_WORKSPACE)
    assert proof.status == REFUTED and proof.bound is None
    x = point_of(proof)
    assert all(abs(x[f"x{i + 1}"]) <= c for i, c in enumerate(SINGULAR_WORKSPACE))
    with precision(128):
        c2 = arb_robot(CENTRED_ARM).elbow_cosine(objects([arb(x["x1"]), arb(x["x2"])]))
        sine_squared = 1 - c2 * c2
    assert sine_squared <= 0  # the ball excludes sin^2 q2 > 0: J is singular there


def test_a_box_that_cannot_be_proved_at_the_minimum_width_is_where_it_stuck() -> None:
    proof = prove_inertia(Robot(), (0.15, 0.15), min_width=0.5)
    assert proof.status == NOT_PROVED and proof.counterpoint is None
    assert proof.stuck is not None and proof.boxes == 1
    assert [(i.low, i.high) for i in proof.stuck] == [(-0.15, 0.15), (-0.15, 0.15)]


@pytest.mark.parametrize("prove", [prove_property_2, prove_property_3])
def test_properties_2_and_3_are_identities_of_the_paper_plant(prove: object) -> None:
    proof = prove(Robot())  # type: ignore[operator]
    assert proof.status == PROVED, proof
    assert "sin(q2)" in proof.detail and proof.min_width is None


def residual(robot: Robot, state: dict[str, float]) -> list[arb]:
    """Mx phi1 + Cx phi2 - psi theta of ``robot``'s functions in balls at ``state``."""
    balls = arb_robot(robot)

    def vector(name: str) -> np.ndarray:
        return objects([arb(state[f"{name}{i}"]) for i in (1, 2)])

    q, qdot, phi1, phi2 = vector("q"), vector("qdot"), vector("phi1_"), vector("phi2_")
    left = matvec(balls.task_inertia(q), phi1) + matvec(balls.task_coriolis(q, qdot), phi2)
    theta = objects([balls.m1, balls.m2])
    return list(left - matvec(balls.regressor(phi1, phi2, q, qdot), theta))


def test_a_regressor_with_one_wrong_entry_is_refuted_at_a_certified_state() -> None:
    proof = prove_property_3(WrongRegressor())
    assert proof.status == REFUTED, proof
    state = point_of(proof)
    with precision(128):
        wrong, right = residual(WrongRegressor(), state), residual(Robot(), state)
    assert any(not r.contains(0) for r in wrong)  # the ball excludes the claimed 0
    assert all(r.contains(0) for r in right)
    assert prove_property_2(WrongRegressor()).status == PROVED  # the regressor is not in it


AGREEING = [
    ("paper arm", Robot(), ("proved", "proved", "proved")),
    ("negative mass", Robot(m1=-1.4), ("refuted", "proved", "proved")),
    ("wrong regressor", WrongRegressor(), ("proved", "proved", "refuted")),
]


@pytest.mark.parametrize(("name", "robot", "verdicts"), AGREEING, ids=[a[0] for a in AGREEING])
def test_the_proofs_and_the_sampled_checks_agree(
    name: str, robot: Robot, verdicts: tuple[str, str, str]
) -> None:
    """A second derivation of each verdict: the harness's sampled checks of Properties 1-3 on
    the paper-static workspace find violated exactly what the proofs refute."""
    scenario = SCENARIOS["paper-static"].make()
    proofs = (
        prove_inertia(robot, scenario.constraint.bound().tolist(), scenario.elbow),
        prove_property_2(robot),
        prove_property_3(robot),
    )
    assert tuple(p.status for p in proofs) == verdicts
    space = dataclasses.replace(workspace(scenario), robot=robot)
    sampled = tuple(check(space).status for check in (property_1, property_2, property_3))
    assert sampled == tuple("violated" if v == REFUTED else "holds" for v in verdicts)
