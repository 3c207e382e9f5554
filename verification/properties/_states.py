"""State properties: claims checked at sampled states of the closed loop, without simulating.

``alpha_c1`` is here; the steps of the proof are in :mod:`verification.properties._proof`.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from controller import Scenario
from controller.designs import design_of
from verification.catalog import STATE_PROPERTIES
from verification.properties._closed_loop import KERNEL, Implementation, _moved, _pairs
from verification.properties._proof import proof_steps
from verification.properties._tolerances import C1_OFFSET, C1_TOLERANCE, FD_STEP
from verification.properties._verdict import Verdict, _dispatch, _worst_sample
from verification.scenarios import SampledStates

Array = NDArray[np.float64]


def alpha_c1(
    scenario: Scenario,
    states: SampledStates,
    offset: float = C1_OFFSET,
    implementation: Implementation = KERNEL,
) -> Verdict:
    """``alpha_i`` and ``d alpha_i / d z_i`` continuous at ``z_i = 0`` (20).

    It checks the law as run.

    At each sampled time and axis, the end-effector is placed at ``z_i = 0`` and at
    ``z_i = +-eps`` (``eps = offset min(ka_i, kb_i)``), the other axis at its sampled position, and
    the one-sided difference quotients of ``alpha_i`` must agree within ``C1_TOLERANCE (1 +
    |slope|)``: rounding in them is ~1e-8 relative, while a jump of ``d alpha / dz`` of the size
    of the damping term (``>= sqrt(lambda)``) exceeds it by orders of magnitude.
    """
    base = implementation.signals(scenario, states.t, states.y)
    x, xd = _pairs(base, "x"), _pairs(base, "xd")
    positions = []
    for axis in (0, 1):
        k = np.minimum(_pairs(base, "ka")[:, axis], _pairs(base, "kb")[:, axis])
        for shift in (-offset * k, 0.0 * k, offset * k):
            position = x.copy()
            position[:, axis] = xd[:, axis] + shift
            positions.append(position)
    moved = _moved(scenario, states, positions, implementation)
    candidates: list[tuple[Array, Callable[[int], str]]] = []
    for axis in (0, 1):
        rows = moved[3 * axis : 3 * axis + 3]
        a_minus, a_zero, a_plus = (_pairs(r, "alpha")[:, axis] for r in rows)
        z_minus, z_zero, z_plus = (_pairs(r, "z")[:, axis] for r in rows)
        left = (a_zero - a_minus) / (z_zero - z_minus)
        right = (a_plus - a_zero) / (z_plus - z_zero)
        tolerance = C1_TOLERANCE * (1.0 + np.abs(left))
        margin = (tolerance - np.abs(right - left)) / tolerance

        def describe(j: int, axis: int = axis, left: Array = left, right: Array = right) -> str:
            return (
                f"axis {axis + 1} at t = {states.t[j]:.4g}: d alpha/dz = {left[j]:.6g} (z -> 0-) "
                f"vs {right[j]:.6g} (z -> 0+)"
            )

        candidates.append((margin, describe))
    return _worst_sample("alpha_c1", candidates, states.t)


def check_states(
    scenario: Scenario,
    states: SampledStates,
    names: tuple[str, ...] = STATE_PROPERTIES,
    step: float = FD_STEP,
    implementation: Implementation = KERNEL,
) -> dict[str, Verdict]:
    """The state properties among ``names``, by name.

    ``step`` is the finite-difference step, ``implementation`` the closed loop they read (the
    compiled kernel, or ``controller/``).
    """
    table = {
        "alpha_c1": lambda: alpha_c1(scenario, states, implementation=implementation),
        "proof_steps": lambda: proof_steps(scenario, states, step, implementation),
    }
    return _dispatch(table, names, design_of(scenario), "state")


#: How the state properties are re-checked: with a different finite-difference step, so that
#: an artifact of rounding (which scales like 1/step) or of truncation (like step^2) changes
#: while a real defect does not. ``alpha_c1``: offsets 100 times larger (rounding 100 times
#: smaller; the cubic term's share of the slope, 3 kz eps^2, stays below 1e-6 of it).
#: ``proof_steps``: a step 10 times larger (rounding allowance 10 times smaller; the
#: truncation error is estimated by the differences themselves).
STATE_RECHECK = {"alpha_c1": ("offset", 1e-4), "proof_steps": ("step", FD_STEP * 10)}


def recheck_states(scenario: Scenario, states: SampledStates, name: str) -> tuple[str, Verdict]:
    """State property ``name`` again with its :data:`STATE_RECHECK` step.

    It returns how, and the verdict.
    """
    what, value = STATE_RECHECK[name]
    checks: dict[str, Callable[[], Verdict]] = {
        "alpha_c1": lambda: alpha_c1(scenario, states, offset=value),
        "proof_steps": lambda: proof_steps(scenario, states, step=value),
    }
    return f"finite differences, {what} {value:g}", checks[name]()
