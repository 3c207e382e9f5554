"""The strategies build only valid scenarios and shrink toward the paper's."""

from __future__ import annotations

import numpy as np
from hypothesis import find, given, settings

from controller import paper_dynamic, paper_static
from verification import simulate
from verification.strategies import sampled_states, scenarios


@given(scenarios(paper_static(), "sign-corrected"))
def test_every_drawn_scenario_is_valid_and_simulates(scenario) -> None:
    # Scenario() has already checked Assumptions 1-3 and (33); a refusal would raise here.
    trace = simulate(scenario.replace(horizon=2.0))
    assert trace.status.completed, trace.status
    assert np.all(np.isfinite(trace.x))


@given(scenarios(paper_dynamic()).flatmap(lambda s: sampled_states(s).map(lambda st: (s, st))))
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
