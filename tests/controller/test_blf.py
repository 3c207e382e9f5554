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


@pytest.mark.parametrize("make", [paper_static, paper_dynamic], ids=["static", "dynamic"])
def test_inequality_21_makes_v1_fall_by_rho_when_v_is_zero(make, rng: np.random.Generator) -> None:
    """(19)-(22) with ``v = 0``: moving with ``xdot = alpha``, ``V1`` falls at least by ``rho``.

    ``V1_dot`` is taken by central differences of ``V1`` (11) along ``(t, x) -> (t + h, x + h
    alpha)``, not from any formula of the proof; (21) is what makes the ``-z S`` term of (20)
    outweigh ``z k_dot / k``, so the bound fails if the damping rate is wrong.
    """
    scenario = make(law="sign-corrected")
    gains = scenario.gains
    t = rng.uniform(0, scenario.horizon, 400)
    reference, constraint = scenario.signals_at(t)
    limits = blf.barrier_limits(constraint, reference)
    fraction = rng.uniform(-0.9, 0.9, (400, 2))
    z = np.where(fraction > 0, fraction * limits.k_b, fraction * limits.k_a)
    x = reference.xd + z

    def v1_at(time: np.ndarray, position: np.ndarray) -> np.ndarray:
        ref, con = scenario.signals_at(time)
        return blf.barrier_energy(position - ref.xd, blf.barrier_limits(con, ref))

    alpha = blf.stabilising_function(z, limits, reference.xd_dot, gains)
    h = 1e-6
    v1_dot = (v1_at(t + h, x + h * alpha) - v1_at(t - h, x - h * alpha)) / (2 * h)
    xi = blf.barrier_variable(z, limits)
    rho = np.sum(np.asarray(gains.Kz) * xi**4 / (1 - xi**2), axis=1)
    # Central differences err by O(h^2) and by rounding ~1e-16 V1 / h, far below 1e-6.
    assert np.all(v1_dot <= -rho + 1e-6), np.max(v1_dot + rho)
    assert np.any(v1_dot < -rho - 1e-3), "the damping term should make V1 fall faster than rho"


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


def test_coupling_is_minus_the_gradient_of_v1(rng: np.random.Generator) -> None:
    """``g_i = -dV1/dz_i`` (31), so ``v^T g`` cancels the cross term of (22) in (32).

    The gradient is taken by central differences of ``V1`` (11), on each side of ``z = 0``.
    """
    limits = random_limits(rng, 100)
    fraction = rng.uniform(-0.99, 0.99, (100, 2))
    z = np.where(fraction > 0, fraction * limits.k_b, fraction * limits.k_a)
    h = 1e-6 * np.minimum(limits.k_a, limits.k_b)
    gradient = np.empty_like(z)
    for axis in (0, 1):
        step = np.zeros_like(z)
        step[:, axis] = h[:, axis]
        gradient[:, axis] = (
            blf.barrier_energy(z + step, limits) - blf.barrier_energy(z - step, limits)
        ) / (2 * h[:, axis])
    # Truncation, O(h^2) times the third derivative of V1, is ~1e-7 relative here; rounding
    # is ~10 ulps of V1 over the step 2h.
    rounding = 1e-15 * blf.barrier_energy(z, limits)[:, None] / h
    assert_allclose(blf.coupling(z, limits), -gradient, rtol=1e-5, atol=float(rounding.max()))
