"""The benchmark's numpy baseline computes the same closed loop as the harness."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
from numpy.testing import assert_allclose

from controller import initial_state, paper_static, vector_field

sys.path.insert(0, str(Path(__file__).parents[2] / "benchmarks"))
import baseline


def test_baseline_field_equals_the_controller_field(rng: np.random.Generator) -> None:
    scenario = paper_static()
    assert_allclose(baseline.initial_state(), initial_state(scenario), atol=1e-15)
    compared = 0
    for _ in range(50):
        t = rng.uniform(0, 30)
        state = initial_state(scenario) + np.concatenate(
            (rng.normal(0, 0.05, 2), rng.normal(0, 1, 2), rng.normal(0, 1, 2))
        )
        expected = vector_field(scenario, t, state)
        if np.isnan(expected).any():
            continue
        assert_allclose(baseline.rhs(t, state), expected, rtol=1e-10, atol=1e-10)
        compared += 1
    assert compared >= 25, f"only {compared} of 50 states were inside the barrier's domain"
