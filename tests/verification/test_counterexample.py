"""Scenario JSON round-trips exactly; files are written atomically; confirmation re-checks."""

from __future__ import annotations

import json
from pathlib import Path

from hypothesis import given

from controller import Gains, paper_dynamic, paper_static
from verification.counterexample import (
    confirm,
    scenario_from_json,
    scenario_to_json,
    write_atomic,
)
from verification.strategies import scenarios


@given(scenarios(paper_dynamic()))
def test_scenario_json_round_trip_is_exact(scenario) -> None:
    text = json.dumps(scenario_to_json(scenario))
    assert scenario_from_json(json.loads(text)) == scenario


def test_write_atomic_replaces_whole_files(tmp_path: Path) -> None:
    target = tmp_path / "a" / "b.json"
    write_atomic(target, b"first")
    write_atomic(target, b"second")
    assert target.read_bytes() == b"second"
    assert [p.name for p in target.parent.iterdir()] == ["b.json"]


def test_confirmation_on_the_reference_path() -> None:
    confirmation, trace = confirm(
        paper_static(gains=Gains(Kv=(1e-3, 1e-3)), horizon=4.0), "barrier"
    )
    assert confirmation.confirmed and "DOP853" in confirmation.method
    assert trace is not None and trace.rtol == 1e-10
    holding, _ = confirm(paper_static(law="sign-corrected", horizon=4.0), "barrier")
    assert not holding.confirmed
