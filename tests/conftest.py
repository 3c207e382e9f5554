"""Shared fixtures and Hypothesis settings profiles (dev, ci, thorough, replay)."""

from __future__ import annotations

import os

import numpy as np
import pytest
from hypothesis import HealthCheck, Phase, settings

# Simulations are slow next to Hypothesis's defaults: no deadline, and no explain phase (it
# re-runs a failing example many times to report which parts matter).
_slow = {
    "deadline": None,
    "suppress_health_check": [HealthCheck.too_slow],
    "phases": [Phase.explicit, Phase.reuse, Phase.generate, Phase.target, Phase.shrink],
}
settings.register_profile("dev", max_examples=25, **_slow)
settings.register_profile("ci", max_examples=25, derandomize=True, print_blob=True, **_slow)
settings.register_profile("thorough", max_examples=1000, **_slow)
settings.register_profile(
    "replay", max_examples=1, **{**_slow, "phases": [Phase.explicit, Phase.reuse]}
)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci" if os.environ.get("CI") else "dev"))


@pytest.fixture
def rng() -> np.random.Generator:
    """A seeded generator, so that random-state tests are reproducible."""
    return np.random.default_rng(20261214)
