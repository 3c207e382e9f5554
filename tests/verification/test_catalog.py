"""Every property of the catalogue has its check, its unit and, for a state property, its
re-check: adding a property is its descriptor in ``_catalog`` and its check in ``properties``."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from rerun.chunk import RrdReader

from controller import initial_state, paper_static
from verification import catalog as _catalog
from verification import properties, simulate
from verification.panel import Panel
from verification.recordings import write_recording
from verification.scenarios import SampledStates
from verification.search import run_check


def test_the_catalogue_names_each_property_once_trace_properties_first() -> None:
    names = [p.name for p in _catalog.CATALOG]
    assert len(set(names)) == len(names)
    assert list(_catalog.PROPERTIES) == names
    assert set(_catalog.INSTANT_PROPERTIES) <= set(_catalog.TRACE_PROPERTIES)


def test_a_search_reports_every_property_with_its_catalogued_claim(tmp_path: Path) -> None:
    summary = run_check(
        paper_static(law="sign-corrected", horizon=0.5),
        scenario_name="paper-static",
        law="sign-corrected",
        examples=2,
        seed=0,
        out=tmp_path,
    )
    claims = {name: result.claim for name, result in summary.properties.items()}
    assert claims == {p.name: p.claim for p in _catalog.CATALOG}


def _series_names(path: Path) -> list[str]:
    reader = RrdReader(path)
    return [
        name
        for chunk in reader.store().stream()
        if "SeriesLines:names" in (batch := chunk.to_record_batch()).schema.names
        for row in batch.column("SeriesLines:names").to_pylist()
        for name in row or []
    ]


def test_a_recording_names_each_trace_propertys_margin_in_its_catalogued_unit(
    tmp_path: Path,
) -> None:
    """Every trace property with a margin over time (``convergence`` has none on a finite
    horizon) is plotted under its name and the catalogue's unit."""
    trace = simulate(paper_static(horizon=0.5))
    plotted = {}
    for name, verdict in properties.check_trace(trace).items():
        series = properties.with_series(trace, verdict).series
        if series is not None and len(series):
            plotted[name] = verdict
    assert set(plotted) == set(_catalog.TRACE_PROPERTIES) - {"convergence"}
    for name, verdict in plotted.items():
        panel = Panel(
            claim=_catalog.BY_NAME[name].claim,
            design="tv-asymmetric-blf",
            law=trace.scenario.law,
            outcome="confirmed",
            kind="",
            what_happened="",
            confirmation="",
            faithfulness="",
            changes=(),
        )
        path = write_recording(tmp_path / f"{name}.rrd", trace, verdict, {}, panel)
        assert f"{name} margin [{_catalog.BY_NAME[name].unit}]" in _series_names(path), name


def test_every_catalogued_property_is_checked() -> None:
    scenario = paper_static(horizon=0.2)
    verdicts = properties.check_trace(simulate(scenario))
    assert list(verdicts) == list(_catalog.TRACE_PROPERTIES)
    y = np.tile(initial_state(scenario), (3, 1))
    states = SampledStates(np.array([0.0, 0.1, 0.2]), y)
    assert list(properties.check_states(scenario, states)) == list(_catalog.STATE_PROPERTIES)
    assert set(properties.STATE_RECHECK) == set(_catalog.STATE_PROPERTIES)
    for name in _catalog.STATE_PROPERTIES:
        method, verdict = properties.recheck_states(scenario, states, name)
        assert verdict.name == name and f"{properties.STATE_RECHECK[name][1]:g}" in method


def test_a_name_without_a_check_is_refused_not_skipped() -> None:
    trace = simulate(paper_static(horizon=0.2))
    with pytest.raises(ValueError, match="no trace property 'alpha_c1'"):
        properties.check_trace(trace, ("barrier", "alpha_c1"))
