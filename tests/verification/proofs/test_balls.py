"""Jets over arb balls: controller/'s code on them, against finite differences and doubles."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest
from flint import arb
from numpy.testing import assert_allclose

from controller import Robot
from verification.proofs import (
    Jet,
    Undecided,
    ball,
    ball_robot,
    leaf,
    lower_float,
    objects,
    power,
    precision,
    upper_float,
)


def test_a_ball_covers_its_box(rng: np.random.Generator) -> None:
    for low, high in np.sort(rng.uniform(-3, 3, (50, 2)), axis=1):
        b = ball(float(low), float(high))
        assert b.contains(arb(float(low))) and b.contains(arb(float(high)))


def test_controllers_task_inertia_on_jets_has_the_finite_differences_slopes() -> None:
    """The jets' slopes of controller/'s Mx(q) are its derivatives: a second derivation by
    central differences of controller/'s double evaluation."""
    robot, q, h = Robot(), np.array([0.4, 1.1]), 1e-6
    with precision(128):
        mx = ball_robot(robot).task_inertia(objects(Jet.variables([arb(v) for v in q])))
    for k in (0, 1):
        step = h * np.eye(2)[k]
        difference = (robot.task_inertia(q + step) - robot.task_inertia(q - step)) / (2 * h)
        slope = np.array([[float(leaf(mx[i, j].slopes[k]).mid()) for j in (0, 1)] for i in (0, 1)])
        assert_allclose(slope, difference, rtol=1e-7, atol=1e-9)
    value = np.array([[float(leaf(mx[i, j]).mid()) for j in (0, 1)] for i in (0, 1)])
    assert_allclose(value, robot.task_inertia(q), rtol=1e-13)


def test_a_comparison_of_overlapping_balls_is_undecided_not_false() -> None:
    """arb answers False where a ball straddles the threshold, and np.where would then take one
    branch for the whole ball; a jet refuses."""
    straddling = Jet(arb(0.5, 0.1))
    assert not (arb(0.5, 0.1) < 0.45) and not (arb(0.5, 0.1) >= 0.45)  # arb's silent answer
    with pytest.raises(Undecided):
        _ = straddling < 0.45
    assert straddling < 0.7 and not straddling > 0.7
    with pytest.raises(Undecided):
        np.where(objects([straddling]) > 0.45, 1.0, 0.0)
    same = straddling
    assert straddling == same and (straddling != same) is False  # one variable


def test_integer_powers_of_a_ball_about_zero_are_tight() -> None:
    """python-flint's arb ** 2 of a ball about 0 is nan (exp(2 log x)), and x * x counts x
    twice; power squares the magnitude."""
    x = arb(0, 0.5)
    assert not (x**2).is_finite()
    square = power(x, 2)
    assert square.contains(0) and square.contains(arb(0.25)) and not square.contains(-0.01)
    assert power(arb(-0.3), 3).contains(arb(-0.3) * arb(-0.3) * arb(-0.3))


def test_nested_jets_carry_second_derivatives() -> None:
    inner = Jet(arb(0.7), [arb(1)])
    y = Jet(inner, [Jet(arb(1), [arb(0)])]).sin()
    assert_allclose(float(leaf(y.slopes[0].slopes[0]).mid()), -np.sin(0.7), rtol=1e-14)
    assert_allclose(float(leaf(y.value.slopes[0]).mid()), np.cos(0.7), rtol=1e-14)


def test_non_smooth_operations_poison_the_slopes_or_refuse() -> None:
    about_zero = Jet(arb(0, 0.1), [arb(1)])
    magnitude = abs(about_zero)
    assert leaf(magnitude).contains(0.05) and not magnitude.slopes[0].is_finite()
    with pytest.raises(Undecided):
        Jet(arb(0, 0.1), [arb(1)]).arctan2(Jet(arb(-1), [arb(0)]))  # across atan2's cut
    assert not leaf((1 / about_zero).slopes[0]).is_finite()


def test_the_doubles_of_a_ball_are_on_its_safe_sides() -> None:
    third = arb(1) / 3
    assert Fraction(lower_float(third)) <= Fraction(1, 3) <= Fraction(upper_float(third))
    assert lower_float(arb("nan")) == -np.inf
