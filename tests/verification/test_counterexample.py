"""Scenario JSON round-trips exactly; files are written atomically; confirmation re-checks."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from hypothesis import given

import verification.mutants  # noqa: F401  (registers the mutant laws)
from controller import Gains, paper_dynamic, paper_static
from verification._files import write_atomic
from verification.counterexample import confirm, scenario_from_json, scenario_to_json
from verification.strategies import scenarios


@given(scenarios(paper_dynamic()))
def test_scenario_json_round_trip_is_exact(scenario) -> None:
    text = json.dumps(scenario_to_json(scenario))
    assert scenario_from_json(json.loads(text)) == scenario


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


#: A corrected-law run that stops at the barrier: theta_hat(0) = (theta_1, -theta_2) with
#: Gamma = 0.01 gives V2(0) = 204, so the proof allows 1 - xi^2 down to exp(-408), and the start
#: at 0.999 kc_2 with the velocity along the edge drives xi to within 2e-10 of 1 at t = 0.80 s.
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


def test_an_unresolvable_approach_is_its_own_label_for_barrier_and_constraint_only() -> None:
    scenario = scenario_from_json(APPROACH)
    found, trace = confirm(scenario, "barrier")
    assert found.outcome == "unresolvable" and not found.confirmed
    assert trace is not None and trace.status.outcome.value == "barrier reached"
    gap = 1 - float(abs(trace.xi[-1]).max())
    # The reason states the data: where the run stopped, V2(0), and the proof's floor.
    assert f"1 - |xi| = {gap:.2e}" in found.detail and "V2(0) = 204.1" in found.detail
    assert "1 - xi^2 >= " in found.detail and "the integrator, not the solution" in found.detail
    for name in ("region", "lyapunov", "bounded"):
        other, _ = confirm(scenario, name)
        assert other.outcome != "unresolvable", (name, other)


def test_state_properties_are_rechecked_with_another_step_not_the_same_differences() -> None:
    """Re-running the identical finite differences would confirm any artifact."""
    from verification import properties
    from verification.counterexample import STATE_RECHECK
    from verification.properties import SampledStates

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
