"""Every property of the catalogue has its check, its unit and, for a state property, its
re-check: adding a property is its descriptor in ``_catalog`` and its check in ``properties``."""

from __future__ import annotations

import numpy as np
import pytest

from controller import initial_state, paper_static
from verification import catalog as _catalog
from verification.properties import _checks as properties
from verification.recordings import _recording as recording
from verification.scenarios._space import SampledStates


def test_the_tables_derive_from_the_catalogue() -> None:
    names = [p.name for p in _catalog.CATALOG]
    assert len(set(names)) == len(names)
    assert list(_catalog.PROPERTIES) == names
    assert set(recording.MARGIN_UNITS) == set(names)
    assert set(_catalog.CLAIMS) == set(names)
    assert set(properties.STATE_RECHECK) == set(_catalog.STATE_PROPERTIES)
    assert set(_catalog.INSTANT_PROPERTIES) <= set(_catalog.TRACE_PROPERTIES)


def test_every_catalogued_property_is_checked() -> None:
    from verification import simulate

    scenario = paper_static(horizon=0.2)
    verdicts = properties.check_trace(simulate(scenario))
    assert list(verdicts) == list(_catalog.TRACE_PROPERTIES)
    y = np.tile(initial_state(scenario), (3, 1))
    states = SampledStates(np.array([0.0, 0.1, 0.2]), y)
    assert list(properties.check_states(scenario, states)) == list(_catalog.STATE_PROPERTIES)
    for name in _catalog.STATE_PROPERTIES:
        method, verdict = properties.recheck_states(scenario, states, name)
        assert verdict.name == name and f"{properties.STATE_RECHECK[name][1]:g}" in method


def test_a_name_without_a_check_is_refused_not_skipped() -> None:
    from verification import simulate

    trace = simulate(paper_static(horizon=0.2))
    with pytest.raises(ValueError, match="no trace property 'alpha_c1'"):
        properties.check_trace(trace, ("barrier", "alpha_c1"))
