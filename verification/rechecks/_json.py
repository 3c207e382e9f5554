"""Scenarios as JSON, so that a counterexample file is the scenario it names.

:func:`scenario_to_json` and :func:`scenario_from_json` round-trip a scenario exactly (floats
included).
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
from numpy.typing import NDArray

from controller import (
    BreathingBox,
    Circle,
    EllipseConstraint,
    Gains,
    Lissajous,
    Robot,
    Scenario,
    StaticBox,
)

Array = NDArray[np.float64]


_SHAPES: dict[str, type] = {
    cls.__name__: cls for cls in (StaticBox, EllipseConstraint, BreathingBox, Circle, Lissajous)
}


def _plain(value: Any) -> Any:
    if isinstance(value, tuple | list):
        return [_plain(v) for v in value]
    return value


def scenario_to_json(scenario: Scenario) -> dict[str, Any]:
    """A JSON-ready description of a scenario; shapes carry their class name as ``type``."""
    out: dict[str, Any] = {}
    for f in dataclasses.fields(scenario):
        value = getattr(scenario, f.name)
        if value is None and f.default is None:
            continue  # absent is the default (no torque limit): descriptions written before
            # the field existed read the same, and so do their hashes
        if dataclasses.is_dataclass(value) and not isinstance(value, type):
            entry = {g.name: _plain(getattr(value, g.name)) for g in dataclasses.fields(value)}
            if type(value).__name__ in _SHAPES:
                entry = {"type": type(value).__name__, **entry}
            out[f.name] = entry
        else:
            out[f.name] = _plain(value)
    return out


def scenario_from_json(data: dict[str, Any]) -> Scenario:
    """The scenario :func:`scenario_to_json` described, checked again.

    Raises
    ------
    ScenarioError
        If it breaks an assumption or a field has the wrong type or length (as any scenario).
    ValueError
        For an unknown shape type, a missing part or an unknown field.
    """
    if not isinstance(data, dict):
        raise ValueError(f"not a scenario description: a JSON object is expected, got {data!r}")
    fields = dict(data)
    try:
        for name in ("robot", "gains", "constraint", "reference"):
            if not isinstance(fields.get(name, {}), dict):
                raise ValueError(f"not a scenario description: {name!r} must be an object")
        for name in ("constraint", "reference"):
            if name in fields:
                entry = dict(fields[name])
                kind = entry.pop("type", None)
                if kind not in _SHAPES:
                    raise ValueError(
                        f"not a scenario description: unknown {name} type {kind!r}; "
                        f"known: {', '.join(_SHAPES)}"
                    )
                fields[name] = _SHAPES[kind](**_tuples(entry))
        for name, part in (("robot", Robot), ("gains", Gains)):
            if name in fields:
                fields[name] = part(**_tuples(fields[name]))
        return Scenario(**_tuples(fields))
    except TypeError as error:
        raise ValueError(f"not a scenario description: {error}") from error


def _tuples(entry: dict[str, Any]) -> dict[str, Any]:
    return {k: tuple(v) if isinstance(v, list) else v for k, v in entry.items()}
