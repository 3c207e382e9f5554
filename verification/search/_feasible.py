"""Feasible initial positions per design: the set each theorem guarantees and the set observed.

The paper's headline claim is comparative: time-varying asymmetric limits enlarge the set of
initial positions from which the constraint is kept, compared with constant limits from the
worst-case bound. For one scenario and one design (:mod:`controller.designs`), at rest and with
``theta_hat(0)`` as in the scenario:

- the *guaranteed* set is where the design's theorem keeps ``|x_i(t)| < kc_i(t)``: the box
  :meth:`~controller.designs.Design.start_box` exactly (``|x_i(0)| < kc_i(0)`` for the paper's
  design, ``|x_i(0) - xd_i(0)| < K_i`` for the constant barrier), and nothing for the quadratic
  design, whose theorem bounds the signals but not ``x``;
- the *observed* set is where the simulated closed loop completes the horizon with ``|x_i| <
  kc_i`` at every point judged, estimated by :func:`row_area` over the box in which the
  design's controller is defined at ``t = 0`` (its start box).

What a map simulates (:func:`kept`): where the limits are constant (the constant barrier, the
quadratic design) the field is smooth, and DOP853's 8(5,3) pair runs it in the joint
coordinates at the fast path's tolerances, judging the region at every accepted step and at
three points of the quintic Hermite interpolant inside each
(:meth:`verification.fastpath.FastPath.keeps_region`), which the constant barrier's ringing
needs (docs/explanation/accuracy.md). Anything that pair does not settle (a stage outside the
barrier's domain, a step underflow, a state past its bound) and every kinked field (the paper's
design, a plug-in) is run by the fast path's own integrator
(:func:`verification.fastpath._kernel.integrate` with ``region``), judged at every accepted
step.

:func:`write_feasible` writes both areas in m^2, and their ratios to the constant barrier's, as
JSON, and one map per scenario.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Iterable
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from controller import Scenario, initial_state
from controller.designs import design_of
from verification.simulation import (
    DEFAULT_ATOL,
    DEFAULT_RTOL,
    STATE_BOUND,
    STEP_BUDGET,
    fast_run_from,
    simulate,
)

if TYPE_CHECKING:
    from verification.fastpath import FastPath

Array = NDArray[np.float64]

#: Starts per row and rows of the grid over a design's start box.
GRID = 41
#: Halvings of the step between two grid starts that disagree: the boundary is then known to
#: ``spacing / 2^BISECTIONS``.
BISECTIONS = 8
#: How far inside the box's edge, as a share of its half-width, the end rows and columns start:
#: the edge itself is not an admissible start.
EDGE = 1e-6


@dataclass(frozen=True)
class AreaEstimate:
    """The area of a set in a box from rows of starts, with a bound on its error.

    ``rows`` are the ordinates of the rows (the ``GRID`` cell centres and, first and last, the
    two rows next to the box's edges), ``lengths`` the set's length along each, ``members``
    the membership of the ``GRID x GRID`` centres (row-major, rows of :attr:`rows` ``[1:-1]``),
    ``boundary`` the located boundary points ``(x, y)``.
    """

    area: float
    uncertainty: float
    rows: Array
    lengths: Array
    members: NDArray[np.bool_]
    columns: Array
    boundary: Array


_RowResult = tuple[float, float, list[bool], list[float]]


def _row(
    member: Callable[[float, float], bool],
    y: float,
    points: Array,
    bisections: int,
) -> _RowResult:
    """The set's length along one row, its error bound, the memberships and boundary points.

    ``points`` run from just inside one edge to just inside the other; between two adjacent
    points the set is assumed to change at most once (a narrower excursion is not seen), and
    where it changes the crossing is bisected.
    """
    inside = [member(float(x), y) for x in points]
    length, error, crossings = 0.0, 0.0, []
    for a, b, ina, inb in zip(points[:-1], points[1:], inside[:-1], inside[1:], strict=True):
        if ina and inb:
            length += b - a
        elif ina != inb:
            low, high = (a, b) if ina else (b, a)  # low in, high out
            for _ in range(bisections):
                middle = 0.5 * (low + high)
                if member(float(middle), y):
                    low = middle
                else:
                    high = middle
            crossing = 0.5 * (low + high)
            length += abs(crossing - (a if ina else b))
            error += 0.5 * abs(high - low)
            crossings.append(float(crossing))
    return length, error, inside, crossings


def row_area(
    member: Callable[[float, float], bool],
    centre: Array,
    half: Array,
    grid: int = GRID,
    bisections: int = BISECTIONS,
    map_rows: Callable[..., Iterable[_RowResult]] = map,
    on_row: Callable[[int, int], None] | None = None,
) -> AreaEstimate:
    """The area of ``{p : member(p)}`` in the box ``centre +- half`` from rows of starts.

    Each of ``grid`` rows (cell centres in the second coordinate) is sampled at ``grid`` cell
    centres and at two points just inside the box's edges; where adjacent samples disagree, the
    crossing is bisected ``bisections`` times. Two more rows just inside the box's lower and
    upper edges bound what lies between the first or last row and the edge. The area is the
    midpoint rule over the rows, ``sum_j L_j dy``.

    The uncertainty bounds the error under two stated assumptions: along a row the set changes
    at most once between adjacent samples, and the length ``L(y)`` is monotone between adjacent
    rows (both hold for a convex set, and for every set bounded by a few smooth arcs once the
    grid resolves them). Then the half-cell between rows ``j`` and ``j + 1`` errs by at most
    ``|L_{j+1} - L_j| dy / 2``, and each bisected crossing by half its last bracket; the bound is
    the sum of both, plus the strips of width ``EDGE half`` along the edges.

    Parameters
    ----------
    member
        Whether a point ``(x, y)`` belongs to the set.
    centre, half
        The box, ``|p_i - centre_i| < half_i``.
    grid, bisections
        Rows and starts per row; halvings of a step across the boundary.
    map_rows
        How the rows are computed, like the builtin ``map`` (the default); the ``map`` of a
        process pool computes them in parallel (``member`` must then be picklable).
    on_row
        Called with ``(rows done, rows in all)`` as each row is finished.

    Raises
    ------
    ValueError
        For ``grid < 2``, ``bisections < 1`` or a box without area.
    """
    if grid < 2 or bisections < 1 or not np.all(np.asarray(half) > 0):
        raise ValueError(
            f"need grid >= 2, bisections >= 1 and a box with area: grid={grid}, "
            f"bisections={bisections}, half={tuple(np.asarray(half).tolist())}"
        )
    centre, half = np.asarray(centre, dtype=float), np.asarray(half, dtype=float)
    unit = -1.0 + (2.0 * np.arange(grid) + 1.0) / grid
    edge = 1.0 - EDGE
    columns = centre[0] + half[0] * np.concatenate(([-edge], unit, [edge]))
    rows = centre[1] + half[1] * np.concatenate(([-edge], unit, [edge]))
    dy = 2.0 * half[1] / grid
    lengths, errors, members, boundary = [], [], [], []
    along = functools.partial(_row, member, points=columns, bisections=bisections)
    for y, (length, error, inside, crossings) in zip(
        rows, map_rows(along, rows.tolist()), strict=True
    ):
        lengths.append(length)
        errors.append(error)
        members.append(inside[1:-1])
        boundary += [(x, float(y)) for x in crossings]
        if on_row is not None:
            on_row(len(lengths), rows.size)
    lengths_ = np.array(lengths)
    strips = EDGE * (2.0 * half[0] * 2.0 * half[1]) * 2.0  # both pairs of edge strips
    inner = lengths_[1:-1]
    area = float(np.sum(inner) * dy)
    between = np.sum(np.abs(np.diff(lengths_[1:-1]))) * dy  # two half-cells per pair
    ends = (abs(lengths_[1] - lengths_[0]) + abs(lengths_[-1] - lengths_[-2])) * dy / 2.0
    uncertainty = float(np.sum(np.array(errors)[1:-1]) * dy + between + ends + strips)
    return AreaEstimate(
        area=area,
        uncertainty=uncertainty,
        rows=rows,
        lengths=lengths_,
        members=np.array(members[1:-1], dtype=bool),
        columns=columns[1:-1],
        boundary=np.array(boundary, dtype=float).reshape(-1, 2),
    )


def kept(scenario: Scenario) -> bool:
    """Whether the run completes its horizon with ``|x_i| < kc_i`` at every point judged.

    Where the field is smooth the run is :func:`verification.fastpath._dop853.keeps_region`'s,
    judged at every accepted step and three points inside each, and settles the answer if it
    completes or leaves. Otherwise the run is :func:`~verification.simulation.simulate`'s
    fast path with its defaults (:func:`~verification.simulation.fast_run`); its ``x`` and
    ``kc`` are compared at each accepted step by the kernel itself, which ends the run at the
    first step outside (:func:`verification.fastpath._kernel.integrate` with ``region``: the same
    operations as the trace's signals, and the same steps until then, so that a start which
    leaves costs only the run until it leaves), not through the whole trace, whose other
    signals a map does not read (they are 25 % of a run of the paper's design and 39 % of one
    of the constant barrier's). :func:`kept_by_trace` is the answer from the fast path's whole
    trace, judged at its accepted steps.
    """
    from verification.fastpath import fast_path

    return _kept_run(fast_path(scenario), initial_state(scenario))


def _kept_run(path: FastPath, state: Array) -> bool:
    """:func:`kept` of the run from ``state`` on a scenario's fast path.

    It is what :func:`kept` and :class:`_Kept` share.
    """
    from verification import fastpath

    horizon = path.scenario.horizon
    answer = path.keeps_region(state, horizon, DEFAULT_RTOL, DEFAULT_ATOL, STEP_BUDGET, STATE_BOUND)
    if answer in (fastpath.COMPLETED, fastpath.LEFT_REGION):  # else the 5(4) pair's run decides
        return answer == fastpath.COMPLETED
    code, t, y, _, _, _, _, switched = fast_run_from(path, state, horizon, region=True)
    if code != fastpath.COMPLETED:  # LEFT_REGION among them: the answer is known there
        return False
    joint = len(t) if switched < 0 else switched
    if joint == len(t):
        return True
    gap_t, gap_y = np.ascontiguousarray(t[joint:]), np.ascontiguousarray(y[joint:])
    rows = path.signals_along(gap_t, gap_y, fastpath.GAP)
    x = rows[:, [fastpath.SIGNALS.index("x1"), fastpath.SIGNALS.index("x2")]]
    kc = rows[:, [fastpath.SIGNALS.index("kc1"), fastpath.SIGNALS.index("kc2")]]
    return bool(np.all(np.abs(x) < kc))


def kept_by_trace(scenario: Scenario) -> bool:
    """:func:`kept` from the whole trace of :func:`~verification.simulation.simulate`."""
    trace = simulate(scenario)
    return trace.status.completed and bool(np.all(np.abs(trace.x) < trace.kc))


@dataclass(frozen=True)
class Feasible:
    """One design on one scenario: its guaranteed and observed sets of initial positions."""

    design: str
    guaranteed_area: float
    guaranteed_box: tuple[tuple[float, float], tuple[float, float]] | None
    observed: AreaEstimate
    start_box: tuple[tuple[float, float], tuple[float, float]]


@dataclass(frozen=True)
class _Kept:
    """Whether a start at rest at ``(x, y)`` keeps the constraint (:func:`kept`).

    It is picklable, so that rows can be computed in other processes.

    Only the start differs from one start of a map to the next: the kernel and the scenario's
    packed arrays are found once per process, and the joint state at rest is the inverse
    kinematics of ``(x, y)``, as :func:`~controller.closed_loop.initial_state` makes it
    (``qdot = J^-1 0 = 0``), rather than building and validating a scenario per start
    (docs/explanation/performance.md). A start the arm cannot reach goes the whole way, through
    :meth:`~controller.Scenario.replace`, which says why it is refused.
    """

    base: Scenario

    def __post_init__(self) -> None:
        if any(v != 0.0 for v in self.base.initial_velocity):
            raise ValueError(
                f"a map's starts are at rest: initial_velocity={self.base.initial_velocity}"
            )

    def __getstate__(self) -> dict[str, Any]:
        return {"base": self.base}  # not the kernel module found in this process

    @functools.cached_property
    def _path(self) -> FastPath:
        from verification.fastpath import fast_path

        return fast_path(self.base)

    def __call__(self, x: float, y: float) -> bool:
        base = self.base
        q0 = base.robot.inverse_kinematics(np.array([x, y]), base.elbow)
        if not np.all(np.isfinite(q0)):
            return kept(base.replace(initial_position=(x, y)))
        state = np.concatenate((q0, np.zeros(2), np.asarray(base.theta_hat0, float)))
        return _kept_run(self._path, state)


def feasible(
    scenario: Scenario,
    design: str,
    grid: int = GRID,
    bisections: int = BISECTIONS,
    workers: int = 1,
    on_row: Callable[[int, int], None] | None = None,
    pool: ProcessPoolExecutor | None = None,
) -> Feasible:
    """The guaranteed and observed sets of ``design`` on ``scenario`` (law ``sign-corrected``).

    Starts are at rest; everything else is the scenario's. With ``workers > 1`` the rows are
    computed by that many processes (those of ``pool`` if given, which keeps its processes,
    and their loaded kernels, from one map to the next); ``on_row`` is told of each row done
    (:func:`row_area`).
    """
    base = scenario.replace(
        law="sign-corrected",
        design=design,
        initial_velocity=(0.0, 0.0),
        initial_position=_reference_start(scenario),
    )
    unit = design_of(base)
    centre, half = unit.start_box(base)
    box = ((float(centre[0]), float(centre[1])), (float(half[0]), float(half[1])))
    if pool is not None:
        observed = row_area(_Kept(base), centre, half, grid, bisections, pool.map, on_row)
    elif workers > 1:
        with ProcessPoolExecutor(workers) as own:
            observed = row_area(_Kept(base), centre, half, grid, bisections, own.map, on_row)
    else:
        observed = row_area(_Kept(base), centre, half, grid, bisections, on_row=on_row)
    guarantees = unit.has_barrier  # a barrier's theorem keeps x in the region from its box
    return Feasible(
        design=design,
        guaranteed_area=float(4.0 * half[0] * half[1]) if guarantees else 0.0,
        guaranteed_box=box if guarantees else None,
        observed=observed,
        start_box=box,
    )


def _reference_start(scenario: Scenario) -> tuple[float, float]:
    """``xd(0)``: a start every design admits (Assumption 2).

    It is used to build the design's scenario.
    """
    xd0 = scenario.reference.sample(np.array([0.0])).xd[0]
    return float(xd0[0]), float(xd0[1])


BASELINE = "constant-barrier"


def _ratio(value: float, baseline: float) -> float | None:
    return value / baseline if baseline > 0 else None


def to_json(results: dict[str, dict[str, Feasible]], grid: int, bisections: int) -> dict[str, Any]:
    """The areas in m^2 and their ratios to :data:`BASELINE`, per scenario and design."""
    out: dict[str, Any] = {
        "description": "initial positions at rest from which each design keeps |x_i| < kc_i: "
        "guaranteed by its theorem (exact box) and observed in simulation (law "
        f"sign-corrected, {grid} x {grid} starts over its start box, boundary bisected "
        f"{bisections} times along rows; constant limits: DOP853 judged at each step and "
        "3 points inside it, else the fast path judged at each step); areas in m^2",
        "grid": grid,
        "bisections": bisections,
        "scenarios": {},
    }
    for name, by_design in results.items():
        base = by_design.get(BASELINE)
        entry = {}
        for design, f in by_design.items():
            entry[design] = {
                "guaranteed_area": f.guaranteed_area,
                "guaranteed_box": f.guaranteed_box,
                "observed_area": f.observed.area,
                "observed_uncertainty": f.observed.uncertainty,
                "start_box": f.start_box,
                "guaranteed_ratio_to_constant_barrier": _ratio(
                    f.guaranteed_area, base.guaranteed_area if base else 0.0
                ),
                "observed_ratio_to_constant_barrier": _ratio(
                    f.observed.area, base.observed.area if base else 0.0
                ),
            }
        out["scenarios"][name] = entry
    return out


def torque_series_to_json(
    results: dict[str, dict[float | None, dict[str, Feasible]]], grid: int, bisections: int
) -> dict[str, Any]:
    """The observed areas per scenario, torque limit (``None``: none) and design, in m^2.

    Under a limit no theorem applies, so a limit's entry has the observed set only (its
    ``guaranteed_area`` is ``None``); the unlimited entry has both. Per scenario,
    ``beats_constant_barrier`` says at each limit whether the paper's design observes
    ``more`` starts than the constant barrier, ``fewer``, or a ``tie`` (the difference within
    the two areas' uncertainties); ``beats_it_at_every_limit_from`` is the smallest limit of
    the series from which on it has ``more`` at every larger one, and
    ``largest_limit_it_does_not_beat_it`` the largest at which it has not (``None``: none).
    """
    out: dict[str, Any] = {
        "description": "initial positions at rest from which each design keeps |x_i| < kc_i "
        "under actuators that deliver at most tau_max N m per joint (law sign-corrected, "
        f"{grid} x {grid} starts over each design's start box, boundary bisected {bisections} "
        "times along rows); observed in simulation only where a limit is set, since Theorem 1 "
        "assumes none; areas in m^2",
        "grid": grid,
        "bisections": bisections,
        "scenarios": {},
    }
    for name, by_limit in results.items():
        limits: dict[str, Any] = {}
        beats: dict[str, str] = {}
        for limit, by_design in by_limit.items():
            key = "none" if limit is None else f"{limit:g}"
            base = by_design.get(BASELINE)
            limits[key] = {
                design: {
                    "guaranteed_area": f.guaranteed_area if limit is None else None,
                    "observed_area": f.observed.area,
                    "observed_uncertainty": f.observed.uncertainty,
                    "observed_ratio_to_constant_barrier": _ratio(
                        f.observed.area, base.observed.area if base else 0.0
                    ),
                }
                for design, f in by_design.items()
            }
            paper, other = by_design.get("tv-asymmetric-blf"), base
            if paper is not None and other is not None:
                difference = paper.observed.area - other.observed.area
                spread = paper.observed.uncertainty + other.observed.uncertainty
                beats[key] = (
                    "more" if difference > spread else "fewer" if -difference > spread else "tie"
                )
        finite = sorted(float(k) for k in beats if k != "none")
        losing = [k for k in finite if beats[f"{k:g}"] != "more"]
        out["scenarios"][name] = {
            "limits": limits,
            "beats_constant_barrier": beats,
            "beats_it_at_every_limit_from": min(
                (k for k in finite if all(beats[f"{j:g}"] == "more" for j in finite if j >= k)),
                default=None,
            ),
            "largest_limit_it_does_not_beat_it": max(losing, default=None),
        }
    return out


def load_map_integrator() -> None:
    """Load the maps' DOP853 from numba's cache, compiling it there first if it is not.

    The integrator is :meth:`verification.fastpath.FastPath.keeps_region`; loading it is a run of
    one trial step on the paper's scenario under the constant barrier. The 5(4) pair is loaded by
    the first run of any kind.
    """
    from controller import paper_static
    from verification.fastpath import fast_path

    base = paper_static(law="sign-corrected")
    scenario = base.replace(design=BASELINE, initial_position=_reference_start(base))
    fast_path(scenario).keeps_region(
        initial_state(scenario), scenario.horizon, DEFAULT_RTOL, DEFAULT_ATOL, 1, STATE_BOUND
    )


def start_pool(workers: int) -> ProcessPoolExecutor:
    """A pool of ``workers`` processes for :func:`write_feasible`.

    One of them is already loading (on a fresh install: compiling) the maps' DOP853
    (:func:`load_map_integrator`), which takes seconds and can overlap whatever the caller does
    before the maps (``reproduce`` compiles the kernel meanwhile).
    """
    from verification.fastpath import hush_compiling

    # The command's own process says once that it compiles; its workers say nothing more.
    pool = ProcessPoolExecutor(workers, initializer=hush_compiling)
    pool.submit(load_map_integrator)
    return pool
