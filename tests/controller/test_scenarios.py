"""Scenarios: the paper's two, and every assumption a scenario can break."""

from __future__ import annotations

import math

import numpy as np
import pytest

from controller import (
    BreathingBox,
    Circle,
    EllipseConstraint,
    Gains,
    Robot,
    ScenarioError,
    StaticBox,
    evaluate,
    initial_state,
    paper_dynamic,
    paper_static,
    saturated,
    vector_field,
)


def test_paper_scenarios_hold_the_paper_values() -> None:
    for scenario in (paper_static(), paper_dynamic()):
        assert (scenario.robot.m1, scenario.robot.m2) == (1.5, 1.0)
        assert (scenario.robot.l1, scenario.robot.l2) == (0.3, 0.3)
        assert scenario.gains == Gains(lam=1.0, Gamma=(1.0, 1.0), Kv=(1.0, 1.0), Kz=(4.0, 4.0))
        assert scenario.initial_position == (0.0, 0.0) and scenario.initial_velocity == (0.0, 0.0)
        assert scenario.reference == Circle(radius=0.14, rate=0.5)
        assert scenario.law == "paper"
    assert paper_static().constraint == StaticBox((0.15, 0.15))
    assert paper_dynamic().constraint == EllipseConstraint((0.2, 0.15))


def test_overrides_are_checked_again() -> None:
    assert paper_static(horizon=5.0).horizon == 5.0
    with pytest.raises(ScenarioError, match="condition \\(33\\)"):
        paper_static().replace(initial_position=(0.2, 0.0))


@pytest.mark.parametrize(
    ("changes", "assumption", "value"),
    [
        ({"initial_position": (0.15, 0.0)}, "condition (33)", "|x_1(0)| = 0.15"),
        ({"initial_position": (0.0, -0.151)}, "condition (33)", "|x_2(0)| = 0.151"),
        ({"reference": Circle(radius=0.16)}, "Assumption 2", "|xd_1(t=0)| = 0.16"),
        ({"reference": Circle(radius=0.1, center=(0.0, 0.06))}, "Assumption 2", "xd_2"),
        (
            {"constraint": BreathingBox(mean=(0.15, 0.15), amplitude=(0.2, 0.0))},
            "Assumption 3",
            "kc_1",
        ),
        ({"constraint": StaticBox((0.15, -0.15))}, "Assumption 3", "kc_2(t=0) = -0.15"),
        ({"robot": Robot(base=(0.0, -0.5))}, "Assumption 1", "out of reach"),
        ({"robot": Robot(base=(0.0, -0.155))}, "Assumption 1", "singular"),
        ({"robot": Robot(base=(0.0, 0.0))}, "Assumption 1", "nearest point (0.0, 0.0)"),
        ({"robot": Robot(m1=0.0)}, "positive", "robot.m1 = 0.0"),
        ({"robot": Robot(l2=-0.3)}, "positive", "robot.l2 = -0.3"),
        ({"gains": Gains(lam=0.0)}, "positive", "gains.lam = 0.0"),
        ({"gains": Gains(Kv=(1.0, -1.0))}, "positive", "gains.Kv[1] = -1.0"),
        ({"gains": Gains(Gamma=(0.0, 1.0))}, "positive", "gains.Gamma[0] = 0.0"),
        ({"gains": Gains(Kz=(4.0, 0.0))}, "positive", "gains.Kz[1] = 0.0"),
        ({"horizon": 0.0}, "positive", "horizon = 0.0"),
        ({"theta_hat0": (math.nan, 1.0)}, "finite", "scenario.theta_hat0[0] = nan"),
        ({"initial_velocity": (0.0, math.inf)}, "finite", "scenario.initial_velocity[1] = inf"),
        ({"reference": Circle(rate=math.inf)}, "finite", "scenario.reference.rate = inf"),
        ({"law": "nope"}, "adaptation law", "'nope'"),
        ({"robot": Robot(l1=1e300)}, "finite values", "|scenario.robot.l1| = 1e+300 exceeds 1e+06"),
        ({"elbow": 0}, "elbow", "got 0"),
        ({"torque_limit": (5.0, 0.0)}, "torque limits", "torque_limit[1] = 0.0"),
        ({"torque_limit": (-1.0, 5.0)}, "torque limits", "torque_limit[0] = -1.0"),
        ({"torque_limit": (math.inf, 5.0)}, "finite", "scenario.torque_limit[0] = inf"),
    ],
)
def test_broken_assumptions_are_refused_with_their_name_and_value(
    changes: dict, assumption: str, value: str
) -> None:
    with pytest.raises(ScenarioError) as info:
        paper_static(**changes)
    assert assumption in info.value.assumption
    assert value in str(info.value)
    assert isinstance(info.value, ValueError)


def test_assumption_1_covers_the_whole_region_not_only_the_start() -> None:
    """The start is well inside the workspace, but the box's far corner is out of reach."""
    robot = Robot(base=(0.0, -0.44))
    robot.inverse_kinematics(np.array([0.0, 0.0]), 1)  # the start is reachable
    with pytest.raises(ScenarioError, match=r"Assumption 1.*farthest"):
        paper_static(robot=robot)


def test_assumption_2_is_checked_over_the_whole_horizon() -> None:
    """A box that squeezes the circle only near t = 5 pi s is refused; cut short, it is not."""
    box = BreathingBox(mean=(0.151, 0.151), amplitude=(0.0, 0.02), rate=(0.0, 0.3))
    with pytest.raises(ScenarioError, match=r"Assumption 2.*xd_2"):
        paper_static(constraint=box)
    paper_static(constraint=box, horizon=2.0)


@pytest.mark.parametrize(
    ("changes", "field", "expected"),
    [
        ({"theta_hat0": (1.0,)}, "scenario.theta_hat0", "a tuple of 2 real numbers"),
        ({"initial_position": (0.1,)}, "scenario.initial_position", "a tuple of 2"),
        ({"initial_velocity": (0.0, 0.0, 0.0)}, "scenario.initial_velocity", "a tuple of 2"),
        ({"initial_position": [0.0, 0.0]}, "scenario.initial_position", "a tuple of 2"),
        ({"horizon": "30"}, "scenario.horizon", "a real number"),
        ({"elbow": True}, "scenario.elbow", "an integer"),
        ({"law": 3}, "scenario.law", "a string"),
        ({"gains": Gains(Kv=(1.0,))}, "scenario.gains.Kv", "a tuple of 2"),  # type: ignore[arg-type]
        ({"robot": Robot(base=[0.0, -0.35])}, "scenario.robot.base", "a tuple of 2"),  # type: ignore[arg-type]
        ({"reference": Circle(radius=None)}, "scenario.reference.radius", "a real number"),  # type: ignore[arg-type]
        ({"constraint": "box"}, "scenario.constraint", "a Constraint"),
        ({"torque_limit": (5.0,)}, "scenario.torque_limit", "a tuple of 2 real numbers or None"),
        ({"torque_limit": 5.0}, "scenario.torque_limit", "a tuple of 2 real numbers or None"),
    ],
)
def test_every_field_has_its_type_and_length_checked(
    changes: dict, field: str, expected: str
) -> None:
    """Wrong lengths used to reach the compiled kernel (reading past the state) or broadcast."""
    with pytest.raises(ScenarioError) as info:
        paper_static(**changes)
    assert info.value.assumption == "field types"
    assert f"{field} must be {expected}" in str(info.value)


def test_the_plant_receives_the_torque_cut_to_its_limit() -> None:
    """``saturated`` is the clip on doubles, and on balls encloses it (its exact value at
    points, a ball holding the clip of every point of a ball that straddles the limit)."""
    import flint

    tau = np.array([[-7.0, 0.5], [3.0, 2.0], [-1.0, -2.5]])
    np.testing.assert_array_equal(saturated(tau, (2.0, 2.0)), np.clip(tau, -2.0, 2.0))
    assert saturated(tau, None) is tau
    np.testing.assert_array_equal(saturated(tau, (1.0, 3.0))[:, 1], [0.5, 2.0, -2.5])
    balls = np.array([flint.arb(v) for v in (-7.0, 0.5)], dtype=object)
    cut = saturated(balls, (2.0, 2.0))
    assert cut[0] == -2 and cut[1] == flint.arb(0.5)
    straddling = np.array([flint.arb(2.0, 0.5), flint.arb(0.0, 0.1)], dtype=object)
    enclosed = saturated(straddling, (2.0, 2.0))
    for value in (1.5, 1.8, 2.0):  # the clip of points of the first ball
        assert enclosed[0].contains(min(value, 2.0))
    assert enclosed[1].contains(0.05) and enclosed[1].contains(-0.1)


def test_a_limited_scenario_runs_with_the_law_s_torque_cut_at_the_plant() -> None:
    """The law still computes its torque; the plant's joint acceleration is that of the cut
    torque, so the field differs from the unlimited one exactly where the law exceeds it."""
    limited = paper_static(law="sign-corrected", torque_limit=(0.5, 0.5))
    free = limited.replace(torque_limit=None)
    y = initial_state(free) + np.array([0.0, 0.0, 3.0, -2.0, 0.5, 0.5])
    signals = evaluate(free, 0.0, y[0:2], y[2:4], y[4:6])
    assert np.all(np.abs(signals.tau) > 0.5)  # the law asks for more than the limit here
    cut = free.robot.joint_acceleration(y[0:2], y[2:4], np.clip(signals.tau, -0.5, 0.5))
    np.testing.assert_array_equal(vector_field(limited, 0.0, y)[2:4], cut)
    np.testing.assert_array_equal(vector_field(limited, 0.0, y)[[0, 1, 4, 5]],
                                  vector_field(free, 0.0, y)[[0, 1, 4, 5]])  # fmt: skip
    assert not np.array_equal(vector_field(limited, 0.0, y), vector_field(free, 0.0, y))
