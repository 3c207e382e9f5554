"""The committed corpus of counterexamples still fails as recorded (a regression suite)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import verification.mutants  # noqa: F401  (registers the mutant laws)
from verification import properties, simulate
from verification.counterexample import scenario_from_json
from verification.properties import SampledStates

CORPUS = sorted((Path(__file__).parents[1] / "corpus").glob("*.json"))


@pytest.mark.parametrize("path", CORPUS, ids=[p.stem for p in CORPUS])
def test_counterexample_still_fails(path: Path) -> None:
    record = json.loads(path.read_text())
    scenario = scenario_from_json(record["scenario"])
    name = record["property"]
    if name in properties.STATE_PROPERTIES:
        states = SampledStates(np.asarray(record["states"]["t"]), np.asarray(record["states"]["y"]))
        verdict = properties.check_states(scenario, states, (name,))[name]
    else:
        verdict = properties.check_trace(simulate(scenario), (name,))[name]
    assert verdict.violated == record["confirmed"], verdict
    if verdict.violated:
        assert verdict.margin == pytest.approx(record["margin"], rel=1e-3, abs=1e-9)


def test_the_corpus_is_not_empty() -> None:
    assert len(CORPUS) >= 3
