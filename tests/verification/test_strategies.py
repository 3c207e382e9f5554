"""The strategies build only valid scenarios and shrink toward the paper's."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import find, given, settings

from controller import paper_dynamic, paper_static
from verification import simulate
from verification.properties import kernel_alpha, state_signals
from verification.scenarios import sampled_states, scenarios


@given(scenarios(paper_static(), "sign-corrected"))
def test_every_drawn_scenario_is_valid_and_simulates(scenario) -> None:
    # Scenario() has already checked Assumptions 1-3 and (33); a refusal would raise here.
    trace = simulate(scenario.replace(horizon=2.0))
    assert trace.status.completed, trace.status
    assert np.all(np.isfinite(trace.x))


@given(
    scenarios(paper_dynamic()).flatmap(
        lambda s: sampled_states(s, kernel_alpha).map(lambda st: (s, st))
    )
)
def test_sampled_states_lie_inside_the_barrier(pair) -> None:
    scenario, states = pair
    robot = scenario.robot
    x = robot.forward_kinematics(states.y[:, :2])
    reference, limits = scenario.signals_at(states.t)
    ka, kb = limits.kc + reference.xd, limits.kc - reference.xd
    z = x - reference.xd
    assert np.all((-ka < z) & (z < kb))


def test_search_shrinks_toward_the_paper_scenarios() -> None:
    for base in (paper_static(), paper_dynamic()):
        assert find(scenarios(base), lambda s: True, settings=settings(database=None)) == base


def _signal(scenario, states, name):  # type: ignore[no-untyped-def]
    rows = state_signals(scenario, states)
    return np.abs(np.column_stack((rows[f"{name}1"], rows[f"{name}2"])))


@pytest.mark.parametrize(
    "band",
    ["both axes near z = 0", "one axis near z = 0", "near the barrier", "v near 0"],
)
def test_sampled_states_reach_the_bands_where_the_proof_is_tight(band: str) -> None:
    """Each band is a deliberate branch of the strategy, not a one-in-thousands draw.

    A uniform draw of xi over +-0.98 lands with both |xi_i| < 0.02 once in ~2,500 samples.
    """
    scenario = paper_static(law="sign-corrected")

    def reached(states) -> bool:  # type: ignore[no-untyped-def]
        xi, v = _signal(scenario, states, "xi"), _signal(scenario, states, "v")
        inside = np.all(xi < 1.0)
        return bool(
            inside
            and {
                "both axes near z = 0": np.any(np.all((xi > 0) & (xi < 0.02), axis=1)),
                "one axis near z = 0": np.any((xi[:, 0] < 1e-4) & (xi[:, 1] > 0.5)),
                "near the barrier": np.any(xi > 0.999),
                "v near 0": np.any(np.all(v < 1e-6, axis=1) & np.all(xi > 0.1, axis=1)),
            }[band]
        )

    find(
        sampled_states(scenario, kernel_alpha),
        reached,
        settings=settings(database=None, max_examples=2000),
    )


@settings(max_examples=40, deadline=None)
@given(scenarios(paper_static(torque_limit=(5.0, 2.0))), scenarios(paper_static()))
def test_a_base_s_torque_limit_is_kept_or_scaled_and_none_stays_none(limited, free) -> None:
    """Around a limited base each axis' limit is the base's times a factor in [1/2, 2];
    around an unlimited one no draw has a limit."""
    assert free.torque_limit is None
    assert limited.torque_limit is not None
    for got, base in zip(limited.torque_limit, (5.0, 2.0), strict=True):
        assert 0.5 * base <= got <= 2.0 * base


def test_a_limited_search_shrinks_to_the_base_s_limit() -> None:
    """A search for any scenario shrinks toward the base: its limit too."""
    found = find(scenarios(paper_static(torque_limit=(5.0, 2.0))), lambda s: True)
    assert found.torque_limit == (5.0, 2.0)
