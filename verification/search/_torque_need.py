"""The torque a design needs from each start of its feasible map, with an ideal actuator.

Theorem 1 asks the actuators for whatever torque the law computes. For one scenario and design,
at rest and with ``theta_hat(0)`` as in the scenario (the starts of :func:`feasible`'s maps),
:func:`torque_need` runs the closed loop without a limit from each centre of a ``grid x grid``
grid over the design's start box (:meth:`~controller.designs.Design.start_box`) and records the
largest ``|tau_i|`` of each joint over the run's accepted steps: the least limit per joint that
those steps stay within. A start whose run does not complete the horizon with ``|x_i| < kc_i``
at every step has none: it is not in the observed set.

The runs are :func:`~verification.simulation.simulate`'s fast path with its defaults, the
trace the paper's figures come from; the peak is over accepted steps, so a peak between two
steps is not seen (the law's torque is smooth there except where ``z_i`` changes sign).
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Iterable
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from controller import Scenario, ScenarioError
from controller.designs import design_of
from verification.search._feasible import GRID, _reference_start

Array = NDArray[np.float64]


@dataclass(frozen=True)
class TorqueNeed:
    """One design on one scenario: the peak torque per joint of the run from each start.

    ``peak`` is ``(grid, grid, 2)`` in N m, row-major over ``rows`` (the second coordinate) and
    ``columns`` (the first), NaN where the start is not in the observed set; ``kept`` says which
    starts are.
    """

    design: str
    columns: Array
    rows: Array
    peak: Array
    kept: NDArray[np.bool_]
    start_box: tuple[tuple[float, float], tuple[float, float]]

    def summary(self) -> dict[str, Any]:
        """The figures a reader wants: over the observed starts, the largest and the median of
        the larger joint's peak, and the share of the grid observed feasible."""
        larger = self.peak[self.kept].max(axis=-1)  # kept starts have both peaks finite
        return {
            "starts": int(self.kept.size),
            "kept": int(self.kept.sum()),
            "largest_peak": float(larger.max()) if larger.size else None,
            "median_peak": float(np.median(larger)) if larger.size else None,
            "largest_peak_per_joint": (
                self.peak[self.kept].max(axis=0).tolist() if larger.size else None
            ),
        }


def _peak_of_row(base: Scenario, columns: Array, y: float) -> list[list[float]]:
    """The peak ``|tau_i|`` of the run from each ``(x, y)`` of a row; NaN where not kept."""
    from verification.simulation import simulate

    out = []
    for x in columns:
        try:
            trace = simulate(base.replace(initial_position=(float(x), float(y))))
        except ScenarioError:  # a start the arm cannot reach: refused, so not in the set
            out.append([np.nan, np.nan])
            continue
        inside = trace.status.completed and bool(np.all(np.abs(trace.x) < trace.kc))
        tau = np.abs(np.asarray(trace.tau))
        out.append(
            tau.max(axis=0).tolist() if inside and np.all(np.isfinite(tau)) else [np.nan] * 2
        )
    return out


def torque_need(
    scenario: Scenario,
    design: str,
    grid: int = GRID,
    map_rows: Callable[..., Iterable[list[list[float]]]] = map,
    on_row: Callable[[int, int], None] | None = None,
) -> TorqueNeed:
    """The peak torque of the run from each centre of a ``grid x grid`` grid of starts at rest.

    The starts are :func:`feasible`'s: law ``sign-corrected``, no torque limit (the scenario's
    is dropped), over ``design``'s start box. ``map_rows`` is like the builtin ``map`` (that of
    a process pool computes the rows in parallel); ``on_row`` is told ``(rows done, rows)``.

    Raises
    ------
    ValueError
        For ``grid < 1``.
    """
    if grid < 1:
        raise ValueError(f"need grid >= 1, got {grid}")
    base = scenario.replace(
        law="sign-corrected",
        design=design,
        torque_limit=None,
        initial_velocity=(0.0, 0.0),
        initial_position=_reference_start(scenario),
    )
    centre, half = design_of(base).start_box(base)
    unit = -1.0 + (2.0 * np.arange(grid) + 1.0) / grid
    columns, rows = centre[0] + half[0] * unit, centre[1] + half[1] * unit
    peaks = []
    along = functools.partial(_peak_of_row, base, columns)
    for row in map_rows(along, rows.tolist()):
        peaks.append(row)
        if on_row is not None:
            on_row(len(peaks), grid)
    peak = np.array(peaks, dtype=float)
    return TorqueNeed(
        design=design,
        columns=columns,
        rows=rows,
        peak=peak,
        kept=np.all(np.isfinite(peak), axis=-1),
        start_box=((float(centre[0]), float(centre[1])), (float(half[0]), float(half[1]))),
    )


def torque_need_on(
    scenario: Scenario,
    design: str,
    grid: int = GRID,
    pool: ProcessPoolExecutor | None = None,
    on_row: Callable[[int, int], None] | None = None,
) -> TorqueNeed:
    """:func:`torque_need` with its rows on ``pool``'s processes, if given."""
    return torque_need(scenario, design, grid, pool.map if pool else map, on_row)


def torque_need_to_json(results: dict[str, dict[str, TorqueNeed]], grid: int) -> dict[str, Any]:
    """Per scenario and design, the grid of peak torques (``None`` outside the observed set)
    and its summary (:meth:`TorqueNeed.summary`), in N m."""
    out: dict[str, Any] = {
        "description": "per start at rest of each design's map (law sign-corrected, no torque "
        f"limit, {grid} x {grid} cell centres over its start box), the largest |tau_i| per joint "
        "over the run's accepted steps, in N m; null where the run does not keep |x_i| < kc_i "
        "to the horizon",
        "grid": grid,
        "scenarios": {},
    }
    for name, by_design in results.items():
        out["scenarios"][name] = {
            design: {
                **need.summary(),
                "start_box": need.start_box,
                "columns": need.columns.tolist(),
                "rows": need.rows.tolist(),
                "peak": [
                    [
                        None if not np.all(np.isfinite(p)) else [round(float(v), 6) for v in p]
                        for p in row
                    ]
                    for row in need.peak
                ],
            }
            for design, need in by_design.items()
        }
    return out
