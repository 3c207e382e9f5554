"""The BLF controller of Section III against analytic limits and finite differences."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from controller import Gains, blf, evaluate, paper_dynamic, paper_static
from controller.blf import BarrierLimits
from verification import simulate

GAINS = Gains(lam=1.3, Kz=(4.0, 2.5))


def random_limits(rng: np.random.Generator, count: int) -> BarrierLimits:
    shape = (count, 2)
    return BarrierLimits(
        k_a=rng.uniform(0.01, 0.3, shape),
        k_b=rng.uniform(0.01, 0.3, shape),
        k_a_dot=rng.normal(0, 0.2, shape),
        k_b_dot=rng.normal(0, 0.2, shape),
        k_a_ddot=rng.normal(0, 0.2, shape),
        k_b_ddot=rng.normal(0, 0.2, shape),
    )


def test_barrier_energy_eq_11_equals_eq_18(rng: np.random.Generator) -> None:
    limits = random_limits(rng, 200)
    fraction = rng.uniform(-0.999, 0.999, (200, 2))
    z = np.where(fraction > 0, fraction * limits.k_b, fraction * limits.k_a)
    xi = blf.barrier_variable(z, limits)
    assert_allclose(xi, fraction, rtol=1e-12)
    assert_allclose(blf.barrier_energy(z, limits), blf.barrier_energy_from_xi(xi), rtol=1e-10)


def test_barrier_energy_is_infinite_at_and_past_the_barrier() -> None:
    limits = BarrierLimits(*(np.full((1, 2), v) for v in (0.2, 0.1, 0.0, 0.0, 0.0, 0.0)))
    for z in ([0.1, 0.0], [0.3, 0.0], [0.0, -0.2], [0.0, -0.5]):
        assert blf.barrier_energy(np.array([z]), limits)[0] == np.inf


def test_barrier_variable_sign_matches_z(rng: np.random.Generator) -> None:
    limits = random_limits(rng, 100)
    z = rng.normal(0, 0.01, (100, 2))
    assert np.all(np.sign(blf.barrier_variable(z, limits)) == np.sign(z))


@pytest.mark.parametrize("side", [1.0, -1.0])
def test_alpha_and_its_z_derivative_are_continuous_at_zero(
    rng: np.random.Generator, side: float
) -> None:
    """Eq. (20): ``alpha`` and ``d alpha/dz`` tend to the same limits from either side of z = 0."""
    limits = random_limits(rng, 50)
    xd_dot = rng.normal(0, 0.1, (50, 2))
    at_zero = blf.stabilising_function(np.zeros((50, 2)), limits, xd_dot, GAINS)
    slope_zero = blf.stabilising_function_dz(np.zeros((50, 2)), limits, GAINS)
    assert_allclose(at_zero, xd_dot, rtol=1e-14)
    assert_allclose(slope_zero, -blf.damping_rate(limits, GAINS.lam), rtol=1e-14)
    k_min = min(limits.k_a.min(), limits.k_b.min())
    for eps in (1e-5, 1e-6, 1e-7):
        z = np.full((50, 2), side * eps)
        # The one-sided difference quotient and the slope differ from the slope at 0 only by the
        # cubic term, at most 3 kz eps^2 / k^2; 1e-8 covers rounding in the quotient.
        tolerance = 3 * max(GAINS.Kz) * eps**2 / k_min**2 + 1e-8
        quotient = (blf.stabilising_function(z, limits, xd_dot, GAINS) - at_zero) / (side * eps)
        assert_allclose(quotient, slope_zero, atol=tolerance)
        assert_allclose(blf.stabilising_function_dz(z, limits, GAINS), slope_zero, atol=tolerance)


def test_alpha_z_derivative_by_finite_differences(rng: np.random.Generator) -> None:
    limits = random_limits(rng, 100)
    xd_dot = rng.normal(0, 0.1, (100, 2))
    fraction = rng.uniform(-0.95, 0.95, (100, 2))
    z = np.where(fraction > 0, fraction * limits.k_b, fraction * limits.k_a)
    h = 1e-7
    fd = (
        blf.stabilising_function(z + h, limits, xd_dot, GAINS)
        - blf.stabilising_function(z - h, limits, xd_dot, GAINS)
    ) / (2 * h)
    assert_allclose(blf.stabilising_function_dz(z, limits, GAINS), fd, rtol=1e-6, atol=1e-6)


def test_inequality_21_holds(rng: np.random.Generator) -> None:
    limits = random_limits(rng, 1000)
    z = rng.normal(size=(1000, 2))
    k_dot_over_k = np.where(z > 0, limits.k_b_dot / limits.k_b, limits.k_a_dot / limits.k_a)
    assert np.all(blf.damping_rate(limits, GAINS.lam) + k_dot_over_k >= 0)


@pytest.mark.parametrize("make", [paper_static, paper_dynamic], ids=["static", "dynamic"])
def test_alpha_dot_matches_numerical_time_derivative_along_a_trajectory(make) -> None:
    """Eq. (26): ``alpha`` depends on ``(t, x)`` only, so its rate along the motion is the
    directional derivative along ``(1, xdot)``, taken here by central differences."""
    scenario = make(horizon=12.0)
    trace = simulate(scenario)
    picks = np.linspace(0, len(trace.t) - 1, 200).astype(int)
    t, q, qdot, theta_hat = (
        trace.t[picks],
        trace.q[picks],
        trace.qdot[picks],
        trace.theta_hat[picks],
    )
    signals = evaluate(scenario, t, q, qdot, theta_hat)

    def alpha_at(time: np.ndarray, x: np.ndarray) -> np.ndarray:
        reference, constraint = scenario.signals_at(time)
        limits = blf.barrier_limits(constraint, reference)
        return blf.stabilising_function(x - reference.xd, limits, reference.xd_dot, scenario.gains)

    h = 1e-6
    fd = (
        alpha_at(t + h, signals.x + h * signals.xdot)
        - alpha_at(t - h, signals.x - h * signals.xdot)
    ) / (2 * h)
    assert_allclose(signals.alpha_dot, fd, rtol=1e-5, atol=1e-6 * np.abs(fd).max())


def test_coupling_cancels_the_cross_term_of_eq_22(rng: np.random.Generator) -> None:
    """``v^T g`` equals minus the second sum of eq. (22), so it cancels it in eq. (32)."""
    limits = random_limits(rng, 100)
    fraction = rng.uniform(-0.99, 0.99, (100, 2))
    z = np.where(fraction > 0, fraction * limits.k_b, fraction * limits.k_a)
    v = rng.normal(size=(100, 2))
    xi_a, xi_b = z / limits.k_a, z / limits.k_b
    p = blf.indicator(z)
    cross = p * xi_b * v / (limits.k_b * (1 - xi_b**2)) + (1 - p) * xi_a * v / (
        limits.k_a * (1 - xi_a**2)
    )
    assert_allclose(blf.coupling(z, limits) * v, -cross, rtol=1e-12)
