"""controller/'s field in ball arithmetic against its own double evaluation and the kernel's."""

from __future__ import annotations

import numpy as np
import pytest

from controller import Gains, paper_static, vector_field
from verification.fastpath import HARNESS_DEFECTS
from verification.rechecks import confirm, near_barrier_mismatch_at, near_states
from verification.simulation import GUARD_BITS, Trace, bits_for, rescaled_field

#: Under (28) as printed with Kv = 1e-3 I the end-effector bounces ever closer to the barrier,
#: 1e-19 and deeper, before its energy blows up (tests/verification/test_simulation.py).
SMALL_KV = paper_static(gains=Gains(Kv=(1e-3, 1e-3)), horizon=4.0)


@pytest.fixture(scope="module")
def recheck() -> Trace:
    _, trace = confirm(SMALL_KV, "barrier")
    assert trace is not None
    return trace


def test_far_from_the_barrier_the_balls_are_controllers_double_field(recheck: Trace) -> None:
    """Where double precision holds the state, the ball evaluation is controller/'s own field
    times sigma, to the doubles' rounding: the same equations, a second arithmetic."""
    far = np.flatnonzero(np.isfinite(recheck.u[:, 0]) & (np.min(recheck.gap, axis=1) > 1e-3))
    assert far.size > 10
    for k in far[:: max(1, far.size // 10)]:
        u = recheck.u[k]
        y_gap = np.concatenate((u, recheck.qdot[k], recheck.theta_hat[k]))
        middle, radius = rescaled_field(SMALL_KV, float(recheck.t[k]), y_gap)
        joint = np.concatenate((recheck.q[k], recheck.qdot[k], recheck.theta_hat[k]))
        sigma = float(np.prod(1.0 / np.cosh(u) ** 2))
        double = sigma * vector_field(SMALL_KV, np.asarray(recheck.t[k]), joint)[2:]
        assert np.all(radius < 1e-30 * np.abs(middle) + 1e-300)
        np.testing.assert_allclose(middle, double, rtol=1e-9, atol=1e-12)


def test_the_balls_hold_the_state_and_stop_where_their_precision_would_not() -> None:
    assert bits_for(np.array([0.0, 1.0])) == GUARD_BITS + 3
    assert bits_for(np.array([1e6, 0.0])) is None
    deep = bits_for(np.array([-345.0, 2.0]))
    assert deep is not None and deep > 2 * 345 * 1.4  # a gap of e^-690 needs ~1000 bits


def test_next_to_the_barrier_the_kernel_is_within_its_rounding_of_the_true_field(
    recheck: Trace,
) -> None:
    """States of the bounces, 1e-12 to e^-7500 from the barrier: the kernel's rescaled field
    lies within its derived rounding bound of controller/'s true one at each; the field
    slowed to half there, on the fast path alone, lies 1e10 bounds away."""
    t, y = near_states(recheck, 40)
    assert np.max(np.abs(y[:, 0:2])) > 1000
    share, compared, skipped = near_barrier_mismatch_at(SMALL_KV, t, y)
    assert share <= 1.0 and compared >= 20, (share, compared, skipped)
    slow = next(d for d in HARNESS_DEFECTS if d.name == "near-barrier-slow")
    planted = SMALL_KV.replace(law=slow.planted_law)
    slowed, counted, _ = near_barrier_mismatch_at(planted, t, y)
    assert slowed > 1e10 and counted == compared, slowed
