"""A counterexample file: written, read back and run again through the search's re-checks.

It is written by :func:`counterexample_json`, read back by :func:`load` and run again by
:func:`replay` through the same re-checks as the search.
"""

from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from controller import (
    Scenario,
)
from verification import catalog, properties
from verification.properties import Verdict, stl
from verification.rechecks._confirm import (
    PREFIX_SLACK,
    Confirmation,
    Faithfulness,
    confirm,
    outcome_of,
)
from verification.rechecks._json import scenario_from_json, scenario_to_json
from verification.scenarios import SampledStates
from verification.simulation import Trace, simulate

Array = NDArray[np.float64]


def counterexample_json(
    name: str,
    scenario: Scenario,
    verdict: Verdict,
    confirmation: Confirmation,
    faithfulness: Faithfulness,
    states: SampledStates | None,
    recording: str | None,
    kind: str = "",
    what_happened: str = "",
) -> bytes:
    """The replayable JSON record of a counterexample.

    ``recording`` is the recording's file name, relative to the JSON file's own folder;
    ``kind`` and ``what_happened`` come from :func:`violation_kind`.
    """
    record: dict[str, Any] = {
        "property": name,
        "claim": stl.claim_of(name, verdict.requirement),
        **(
            {"requirement": dataclasses.asdict(verdict.requirement)}
            if verdict.requirement is not None
            else {}
        ),
        "scenario": scenario_to_json(scenario),
        "margin": verdict.margin,
        "time": verdict.time,
        "detail": verdict.detail,
        "kind": kind,
        "what_happened": what_happened,
        "confirmed": outcome_of(confirmation, faithfulness) == "confirmed",
        "outcome": outcome_of(confirmation, faithfulness),
        "confirmation": dataclasses.asdict(confirmation),
        "faithfulness": dataclasses.asdict(faithfulness),
        "recording": recording,
    }
    if states is not None:
        record["states"] = {"t": states.t.tolist(), "y": states.y.tolist()}
    return (json.dumps(record, indent=2, allow_nan=True) + "\n").encode()


class CounterexampleError(ValueError):
    """A counterexample file that cannot be replayed.

    The message names the file and the field at fault.
    """


def load(path: Path) -> tuple[dict[str, Any], Scenario, SampledStates | None]:
    """A counterexample JSON file, checked field by field.

    The fields are its record, its scenario (checked again, as any scenario) and, for a state
    property, its sampled states. An STL requirement's counterexample registers its requirement in
    this process.

    Raises
    ------
    CounterexampleError
        Naming the file and what is wrong with it, before anything is simulated.
    """
    try:
        record = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as error:
        raise CounterexampleError(f"cannot read {path}: {error}") from error
    if not isinstance(record, dict):
        raise CounterexampleError(f"{path} is not a counterexample: a JSON object is expected")
    if "property" not in record and isinstance(record.get("properties"), dict):
        listed = [
            entry["json"]
            for entry in record["properties"].values()
            if isinstance(entry, dict) and isinstance(entry.get("json"), str)
        ]
        hint = f" (such as {listed[0]} beside it)" if listed else ""
        raise CounterexampleError(
            f"{path} is a check's summary, not a counterexample: replay one of the "
            f"counterexample files it lists{hint}"
        )
    name = record.get("property")
    if requirement_in(record, path) is None and name not in catalog.PROPERTIES:
        raise CounterexampleError(
            f"{path}: 'property' must be one of {', '.join(catalog.PROPERTIES)}, got {name!r}"
        )
    if not isinstance(record.get("scenario"), dict):
        raise CounterexampleError(f"{path}: 'scenario' must be a JSON object")
    try:
        scenario = scenario_from_json(record["scenario"])
    except ValueError as error:
        raise CounterexampleError(f"{path}: {error}") from error
    states = None
    if name in catalog.STATE_PROPERTIES:
        raw = record.get("states")
        try:
            t = np.asarray(raw["t"], dtype=np.float64)  # type: ignore[index]
            y = np.asarray(raw["y"], dtype=np.float64)  # type: ignore[index]
        except (KeyError, TypeError, ValueError) as error:
            raise CounterexampleError(
                f"{path}: {name} needs 'states' with 't' and 'y': {error}"
            ) from error
        if t.ndim != 1 or y.shape != (t.size, 6) or not t.size:
            raise CounterexampleError(
                f"{path}: 'states' must hold n times and n states of 6 values, got shapes "
                f"{t.shape} and {y.shape}"
            )
        if not (np.all(np.isfinite(t)) and np.all(np.isfinite(y))):
            raise CounterexampleError(f"{path}: 'states' holds non-finite values")
        states = SampledStates(t, y)
    return record, scenario, states


def requirement_in(record: dict[str, Any], path: Path) -> stl.Requirement | None:
    """The STL requirement a counterexample's record is of, if it is of one.

    It is checked as a check would check it.

    Raises
    ------
    CounterexampleError
        For a ``requirement`` entry without a name, formula and source, or one that names
        another property, a built-in one, or a formula that cannot be monitored.
    """
    given = record.get("requirement")
    name = record.get("property")
    if not isinstance(given, dict) or name in catalog.PROPERTIES:
        return None
    fields = {key: given.get(key) for key in ("name", "formula", "source", "claim")}
    if fields["name"] != name or not all(isinstance(v, str) for v in fields.values()):
        raise CounterexampleError(f"{path}: 'requirement' must give the name, formula and source")
    requirement = stl.Requirement(**fields)  # type: ignore[arg-type]
    try:
        stl.checked([requirement])
    except stl.RequirementError as error:
        raise CounterexampleError(f"{path}: {error}") from error
    return requirement


@dataclass(frozen=True)
class Replayed:
    """A counterexample run again as the search ran it.

    It holds the fast path's verdict on its property, and the artifact re-check's (over the same
    prefix first, then the horizon).
    """

    record: dict[str, Any]
    name: str
    scenario: Scenario
    states: SampledStates | None
    verdict: Verdict
    confirmation: Confirmation
    confirming: Trace | None
    requirement: stl.Requirement | None = None


def replay(path: Path, design: str | None = None) -> Replayed:
    """Run the counterexample in ``path`` again, under ``design`` instead of its own if given.

    This is the one implementation behind the ``replay`` command and the claims' evidence.

    Raises
    ------
    CounterexampleError
        For a file :func:`load` refuses.
    """
    record, scenario, states = load(path)
    if design is not None:
        scenario = scenario.replace(design=design)
    name = record["property"]
    requirement = requirement_in(record, path)
    if states is not None:
        verdict = properties.check_states(scenario, states, (name,))[name]
        until = None
    else:
        verdict = properties.trace_verdict(simulate(scenario), name, requirement)
        until = 2.0 * verdict.time + PREFIX_SLACK if math.isfinite(verdict.time) else None
    confirmation, confirming = confirm(
        scenario, name, states, until=until, at=verdict.time, requirement=requirement
    )
    return Replayed(record, name, scenario, states, verdict, confirmation, confirming, requirement)
