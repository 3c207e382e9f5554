"""Coverage: ranges, histograms and choice counts of the scenarios a check visited."""

from __future__ import annotations

import numpy as np

from controller import Circle, EllipseConstraint, Lissajous, paper_static
from verification.properties import kernel_alpha
from verification.search import BINS, coverage


def test_ranges_histograms_and_choices_match_the_scenarios() -> None:
    masses = np.linspace(0.5, 2.0, 21)
    scenarios = [paper_static(robot=paper_static().robot.__class__(m1=float(m))) for m in masses]
    scenarios.append(
        paper_static(constraint=EllipseConstraint(), reference=Lissajous(), law="sign-corrected")
    )
    found = coverage(scenarios)
    assert found["scenarios"] == 22
    m1 = found["numbers"]["robot.m1"]
    assert m1["min"] == 0.5 and m1["max"] == 2.0 and m1["varied"]
    assert len(m1["histogram"]) == BINS and sum(m1["histogram"]) == 22
    expected, _ = np.histogram([*masses, 1.5], bins=BINS, range=(0.5, 2.0))
    assert m1["histogram"] == expected.tolist()
    assert found["numbers"]["robot.m2"]["varied"] is False
    assert found["numbers"]["constraint.StaticBox.half_width[0]"]["count"] == 21
    assert found["numbers"]["constraint.EllipseConstraint.semi_axes[1]"]["count"] == 1
    assert found["choices"]["constraint type"] == {"EllipseConstraint": 1, "StaticBox": 21}
    assert found["choices"]["reference type"] == {"Circle": 21, "Lissajous": 1}
    assert found["choices"]["law"] == {"paper": 21, "sign-corrected": 1}
    assert Circle().radius == found["numbers"]["reference.Circle.radius"]["min"]


def test_no_scenario_gives_an_empty_coverage() -> None:
    assert coverage([]) == {
        "scenarios": 0,
        "numbers": {},
        "choices": {"constraint type": {}, "reference type": {}, "law": {}, "elbow": {}},
    }


def test_values_a_few_ulps_apart_get_one_bin() -> None:
    """A number that varied only by rounding (seen in a mutant search) cannot be cut into ten
    finite bins; it gets one, and is still reported as varied."""
    m1 = 1.5
    scenarios = [
        paper_static(robot=paper_static().robot.__class__(m1=value))
        for value in (m1, float(np.nextafter(m1, 2.0)), float(np.nextafter(m1, 0.0)))
    ]
    found = coverage(scenarios)["numbers"]["robot.m1"]
    assert found["varied"] and found["histogram"] == [3]


def test_state_coverage_reads_each_states_barrier_variable_and_velocity_error() -> None:
    """Against the strategies' own mapping: a state built at ``xi = (0.5, -0.25)`` with ``v``
    placed at 1e-5 m/s is reported there, at the time share it was drawn at."""
    from verification.scenarios import states_from_units
    from verification.search import state_coverage

    scenario = paper_static(law="sign-corrected")
    # t share, xi fractions, v near 0, v = +-10^(-8 + 6 |u|) with |u| = 0.5, theta_hat.
    row = [0.25, 0.5, -0.25, 1.0, 0.5, -0.5, 0.1, 0.2]
    states = states_from_units(scenario, np.array([row, row]), kernel_alpha)
    found = state_coverage([(scenario, states)])
    assert found["states"] == 2
    numbers = found["numbers"]
    assert numbers["t / horizon"]["min"] == numbers["t / horizon"]["max"] == 0.25
    assert np.isclose(numbers["xi[0]"]["min"], 0.5) and np.isclose(numbers["xi[1]"]["max"], -0.25)
    for axis in (0, 1):
        assert np.isclose(numbers[f"log10 |v[{axis}]| [m/s]"]["min"], -5.0, atol=1e-6)
    assert np.isclose(numbers["theta_hat[1] [kg]"]["max"], 1.6)
    assert numbers["xi[0]"]["varied"] is False and numbers["xi[0]"]["histogram"] == [2]
