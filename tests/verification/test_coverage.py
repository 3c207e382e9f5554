"""Coverage: ranges, histograms and choice counts of the scenarios a check visited."""

from __future__ import annotations

import numpy as np

from controller import Circle, EllipseConstraint, Lissajous, paper_static
from verification.coverage import BINS, coverage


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
