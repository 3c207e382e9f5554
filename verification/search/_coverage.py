"""Coverage: which part of the scenario space a check visited.

A ``holds`` is only as wide as the scenarios it was tested on. This module reduces a set of
scenarios to what a reader needs to see that: for every number a scenario holds (masses,
lengths, base, gains, initial state, estimates, the constraint's and the reference's
parameters, horizon) its range and a 10-bin histogram over that range, and counts per
discrete choice (constraint type, reference type, law, elbow branch).

For the state properties, :func:`state_coverage` does the same for the states they were judged
at: the time as a share of the horizon, each axis' barrier variable ``xi_i``, the decade of
the velocity error ``|v_i|`` and the estimates ``theta_hat_i``.

A number is named by its path in :func:`verification.rechecks._counterexample.scenario_to_json`,
with the shape's type for the constraint's and the reference's fields (their fields differ by
type) and ``[i]`` for a component: ``constraint.StaticBox.half_width[0]``, ``gains.Kv[1]``.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable, Iterable
from typing import Any

import numpy as np

from controller import Scenario
from verification.properties import state_signals
from verification.rechecks import scenario_to_json
from verification.scenarios import SampledStates

#: Bins of each histogram.
BINS = 10

#: The discrete choices counted, and how to read each from a scenario's JSON.
CHOICES: dict[str, Callable[[dict[str, Any]], str]] = {
    "constraint type": lambda d: str(d["constraint"]["type"]),
    "reference type": lambda d: str(d["reference"]["type"]),
    "law": lambda d: str(d["law"]),
    "elbow": lambda d: str(d["elbow"]),
}


def _numbers(value: Any, path: str, out: dict[str, float]) -> None:
    if isinstance(value, bool | str):
        return
    if isinstance(value, int | float):
        out[path] = float(value)
    elif isinstance(value, list | tuple):
        for i, item in enumerate(value):
            _numbers(item, f"{path}[{i}]", out)
    elif isinstance(value, dict):
        kind = value.get("type")
        prefix = f"{path}.{kind}" if isinstance(kind, str) else path
        for key, item in value.items():
            if key != "type":
                _numbers(item, f"{prefix}.{key}" if prefix else key, out)


def coverage(scenarios: Iterable[Scenario]) -> dict[str, Any]:
    """The visited part of the scenario space: ranges, histograms and choice counts.

    Returns
    -------
    dict
        ``{"scenarios": n, "numbers": {path: {"count", "min", "max", "varied", "edges",
        "histogram"}}, "choices": {choice: {option: count}}}``. ``count`` is the number of
        scenarios that hold the number (a shape's fields exist only for that shape);
        ``varied`` whether it took more than one value; ``edges`` the ``BINS + 1`` bin edges
        over ``[min, max]`` and ``histogram`` the counts (a constant number has one bin).
    """
    values: dict[str, list[float]] = {}
    choices: dict[str, Counter[str]] = {name: Counter() for name in CHOICES}
    total = 0
    for scenario in scenarios:
        total += 1
        described = scenario_to_json(scenario)
        for name, read in CHOICES.items():
            choices[name][read(described)] += 1
        found: dict[str, float] = {}
        _numbers(described, "", found)
        for path, number in found.items():
            values.setdefault(path, []).append(number)
    return {
        "scenarios": total,
        "numbers": _summarise(values),
        "choices": {name: dict(sorted(c.items())) for name, c in choices.items()},
    }


def state_coverage(pairs: Iterable[tuple[Scenario, SampledStates]]) -> dict[str, Any]:
    """The visited part of the state properties' space: ``{"states": n, "numbers": ...}``.

    The numbers (each as in :func:`coverage`) are ``t / horizon``, ``xi[i]``,
    ``log10 |v[i]| [m/s]`` (the decade of the velocity error; the sampled states put it from
    1e-8 m/s up) and ``theta_hat[i] [kg]``.
    """
    values: dict[str, list[float]] = {}
    total = 0
    for scenario, states in pairs:
        total += len(states.t)
        signals = state_signals(scenario, states)
        columns = {"t / horizon": np.asarray(states.t) / scenario.horizon}
        for i in (0, 1):
            columns[f"xi[{i}]"] = signals[f"xi{i + 1}"]
            columns[f"log10 |v[{i}]| [m/s]"] = np.log10(np.abs(signals[f"v{i + 1}"]) + 1e-300)
            columns[f"theta_hat[{i}] [kg]"] = np.asarray(states.y)[:, 4 + i]
        for name, column in columns.items():
            values.setdefault(name, []).extend(float(c) for c in column)
    return {"states": total, "numbers": _summarise(values)}


def _summarise(values: dict[str, list[float]]) -> dict[str, Any]:
    """Per number: how many held it, its range, whether it varied, a histogram over the range.

    Values that are not finite (a signal undefined at a state) are counted apart
    (``nonfinite``) and left out of the range and the histogram.
    """
    numbers: dict[str, Any] = {}
    for path in sorted(values):
        every = np.asarray(values[path])
        array = every[np.isfinite(every)]
        nonfinite = int(every.size - array.size)
        if not array.size:
            numbers[path] = {"count": int(every.size), "nonfinite": nonfinite}
            continue
        low, high = float(array.min()), float(array.max())
        varied = high > low
        # Ten bins need ten representable widths: values a few ulps apart get one bin.
        resolvable = high - low > BINS * 4 * np.spacing(max(abs(low), abs(high)))
        counts, edges = np.histogram(array, bins=BINS if resolvable else 1, range=(low, high))
        numbers[path] = {
            "count": int(every.size),
            "nonfinite": nonfinite,
            "min": low,
            "max": high,
            "varied": varied,
            "edges": [float(e) for e in edges],
            "histogram": [int(c) for c in counts],
        }
    return numbers
