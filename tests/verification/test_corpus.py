"""The committed corpus of counterexamples still fails as recorded (a regression suite)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from helpers import CORPUS as CORPUS_FOLDER

from verification import catalog, properties, simulate
from verification.rechecks import scenario_from_json
from verification.scenarios import SampledStates

CORPUS = sorted(CORPUS_FOLDER.glob("*.json"))


@pytest.mark.parametrize("path", CORPUS, ids=[p.stem for p in CORPUS])
def test_counterexample_still_fails(path: Path) -> None:
    record = json.loads(path.read_text())
    scenario = scenario_from_json(record["scenario"])
    name = record["property"]
    if name in catalog.STATE_PROPERTIES:
        states = SampledStates(np.asarray(record["states"]["t"]), np.asarray(record["states"]["y"]))
        verdict = properties.check_states(scenario, states, (name,))[name]
    else:
        verdict = properties.check_trace(simulate(scenario), (name,))[name]
    assert verdict.violated == record["confirmed"], verdict
    if verdict.violated:
        # The same computation on the same arithmetic gives the same margin; rel = 1e-3 leaves
        # room for last-bit differences of libm amplified by the closed loop (the barrier
        # margins, 1 - |xi| ~ 1e-10, are resolved to ~1e-16 / 1e-10 = 1e-6 of themselves).
        assert verdict.margin == pytest.approx(record["margin"], rel=1e-3)


def test_the_corpus_is_not_empty() -> None:
    assert len(CORPUS) >= 3
