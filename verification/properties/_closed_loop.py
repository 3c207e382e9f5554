"""The closed loop the state properties read: the compiled kernel's or ``controller/``'s."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from controller import Scenario, evaluate, vector_field
from verification import fastpath
from verification.fastpath import fast_path
from verification.scenarios import SampledStates

Array = NDArray[np.float64]


def _kernel_rows(scenario: Scenario, t: Array, y: Array) -> dict[str, Array]:
    rows = fast_path(scenario).signals_along(
        np.ascontiguousarray(t, float), np.ascontiguousarray(y, float)
    )
    return {name: rows[:, i] for i, name in enumerate(fastpath.SIGNALS)}


def _kernel_field(scenario: Scenario, t: Array, y: Array) -> Array:
    path = fast_path(scenario)
    out = np.full((len(t), 6), np.nan)
    for j in range(len(t)):
        path.rhs(float(t[j]), np.ascontiguousarray(y[j], dtype=float), out[j])
    return out


def _controller_rows(scenario: Scenario, t: Array, y: Array) -> dict[str, Array]:
    """The signals the state properties read, by the kernel's names, from ``controller/``."""
    with np.errstate(all="ignore"):
        s = evaluate(scenario, np.asarray(t, float), y[:, 0:2], y[:, 2:4], y[:, 4:6])
    pairs = {
        "x": s.x, "xdot": s.xdot, "xd": s.xd, "z": s.z, "xi": s.xi, "ka": s.limits.k_a,
        "kb": s.limits.k_b, "kc": s.kc, "alpha": s.alpha, "v": s.v, "tau": s.tau, "g": s.g,
    }  # fmt: skip
    out = {f"{name}{i + 1}": value[:, i] for name, value in pairs.items() for i in (0, 1)}
    return {**out, "V1": s.V1, "V2": s.V2}


def _controller_field(scenario: Scenario, t: Array, y: Array) -> Array:
    with np.errstate(all="ignore"):
        out: Array = vector_field(scenario, np.asarray(t, float), np.asarray(y, float))
    return out


@dataclass(frozen=True)
class Implementation:
    """Where the state properties read the closed loop.

    They read its signals (by the names of ``fastpath.SIGNALS``) and its field, at times ``t`` and
    states ``y``.
    """

    name: str
    signals: Callable[[Scenario, Array, Array], dict[str, Array]]
    field: Callable[[Scenario, Array, Array], Array]


#: The compiled kernel, which every search reads, and ``controller/``, which a state property's
#: violation is re-evaluated on (:func:`verification.rechecks._counterexample.check_faithful`).
KERNEL = Implementation("the compiled kernel", _kernel_rows, _kernel_field)
CONTROLLER = Implementation("controller/", _controller_rows, _controller_field)


def _signals(scenario: Scenario, t: Array, y: Array) -> dict[str, Array]:
    return KERNEL.signals(scenario, t, y)


def state_signals(scenario: Scenario, states: SampledStates) -> dict[str, Array]:
    """Every closed-loop signal of the kernel at each sampled state.

    The signals are ``xi1``, ``v1``, ``V2``, ... of ``fastpath.SIGNALS``.
    """
    return _signals(scenario, states.t, states.y)


def kernel_alpha(scenario: Scenario, t: Array, y: Array) -> Array:
    """``alpha`` of (20) as the compiled kernel computes it for the law as run.

    Its shape is ``(n, 2)``.
    """
    return _pairs(_signals(scenario, t, y), "alpha")


def _pairs(signals: dict[str, Array], name: str) -> Array:
    return np.column_stack((signals[f"{name}1"], signals[f"{name}2"]))


def _moved(
    scenario: Scenario,
    states: SampledStates,
    positions: list[Array],
    implementation: Implementation,
) -> list[dict[str, Array]]:
    """The signals at each sample with the end-effector at each of ``positions``.

    Each of ``positions`` is ``(n, 2)``, the rest of the state as sampled. The signals come from one
    inverse kinematics and one call of the closed loop: both are row by row, so the values are those
    of one call per position.
    """
    count = len(states.t)
    q = scenario.robot.inverse_kinematics(np.concatenate(positions), scenario.elbow)
    rest = np.tile(states.y[:, 2:], (len(positions), 1))
    rows = implementation.signals(
        scenario, np.tile(states.t, len(positions)), np.column_stack((q, rest))
    )
    return [
        {name: values[j * count : (j + 1) * count] for name, values in rows.items()}
        for j in range(len(positions))
    ]
