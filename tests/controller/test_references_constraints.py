"""Reference trajectories and constraint limits: derivatives against finite differences."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from controller import BreathingBox, Circle, EllipseConstraint, Lissajous, StaticBox

REFERENCES = [Circle(), Circle(radius=0.05, rate=1.7, phase=0.4, center=(0.01, -0.02)), Lissajous()]
CONSTRAINTS = [StaticBox(), EllipseConstraint(), BreathingBox()]
T = np.linspace(0.0, 20.0, 301)
H = 1e-5


def central(f, t: np.ndarray) -> np.ndarray:
    return (f(t + H) - f(t - H)) / (2 * H)


@pytest.mark.parametrize("reference", REFERENCES, ids=repr)
def test_reference_derivatives(reference) -> None:
    s = reference.sample(T)
    assert_allclose(s.xd_dot, central(lambda t: reference.sample(t).xd, T), atol=1e-8)
    assert_allclose(s.xd_ddot, central(lambda t: reference.sample(t).xd_dot, T), atol=1e-8)
    assert np.all(np.abs(s.xd_dot) <= reference.speed_bound() + 1e-15)
    assert np.all(np.abs(s.xd_ddot) <= reference.acceleration_bound() + 1e-15)


def test_paper_circle_is_eq_40() -> None:
    s = Circle().sample(T)
    assert_allclose(s.xd, np.column_stack((0.14 * np.cos(0.5 * T), 0.14 * np.sin(0.5 * T))))


@pytest.mark.parametrize("constraint", CONSTRAINTS, ids=repr)
@pytest.mark.parametrize("reference", REFERENCES, ids=repr)
def test_constraint_derivatives(constraint, reference) -> None:
    def kc(t: np.ndarray, which: str = "kc") -> np.ndarray:
        return getattr(constraint.limits(t, reference.sample(t)), which)

    s = constraint.limits(T, reference.sample(T))
    assert_allclose(s.kc_dot, central(kc, T), atol=1e-8)
    assert_allclose(s.kc_ddot, central(lambda t: kc(t, "kc_dot"), T), atol=1e-7)
    assert np.all(s.kc <= constraint.bound() + 1e-15)


def test_ellipse_limits_are_eq_41() -> None:
    reference = Circle().sample(T)
    kc = EllipseConstraint().limits(T, reference).kc
    xd1, xd2 = reference.xd[:, 0], reference.xd[:, 1]
    assert_allclose(kc[:, 0], 0.2 * np.sqrt(1 - xd2**2 / 0.15**2))
    assert_allclose(kc[:, 1], 0.15 * np.sqrt(1 - xd1**2 / 0.2**2))


def test_region_membership() -> None:
    points = np.array([[0.0, 0.0], [0.149, -0.149], [0.151, 0.0], [0.19, 0.0], [0.15, 0.1]])
    assert StaticBox().region_contains(points, 0.0).tolist() == [True, True, False, False, False]
    assert EllipseConstraint().region_contains(points, 0.0).tolist() == [
        True,
        False,
        True,
        True,
        False,
    ]
    assert BreathingBox(amplitude=(0.0, 0.0)).region_contains(points, 1.0).tolist() == [
        True,
        True,
        False,
        False,
        False,
    ]
