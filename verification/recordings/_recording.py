"""Recording: a counterexample as a Rerun ``.rrd`` file a person can read in a minute.

The file opens on a layout that says what, when, where and why:

- a verdict panel (Markdown): the outcome as a headline (a spurious or unresolvable result
  never reads like a confirmed one), the claim, design and law, what happened, the margin and
  its time, the scenario's changes from the base scenario, the true masses against
  ``theta_hat`` at the violation and both re-checks;
- the task space the right way up (the 2-D view draws +y downward, so ``world`` carries a
  transform flipping y): the arm, the limits box ``kc(t)`` and the stated region, the
  reference, both paths and the violating point, labelled (the title names the rest: their
  labels drawn in the view would cover each other and the arm);
- the margin, ``xi`` with the lines +-1 and ``z_i`` between ``-ka_i`` and ``kb_i`` per axis,
  each with a mark at the violation; the margin and ``xi`` again, zoomed to a window around it
  (a blow-up at the end of a run swamps the full-length scales); ``theta_hat`` against the
  true masses, ``tau`` (under a torque limit, the law's and the applied one), ``V1`` and
  ``V2``. Every view's title names its series and units, and the verdict panel's table their
  colours (the plots' legends would cover the data). A run that stops before its horizon
  shows the signals at the scale of the run before its last tenth (:func:`readable_range`);
  a signal leaving it is marked with a triangle at the edge, and its title says from when;
- the time panel paused, on ``sim_time``, looping over that window. A ``step`` timeline
  (the accepted step's number) stands beside ``sim_time``, since the last steps of a crawl
  toward the barrier can fall within one nanosecond. Every temporal row is sent with explicit
  times, so the file holds no ``log_time`` timeline.

The scenario is stored as recording properties. The file is written to a temporary file and
renamed into place.
"""

from __future__ import annotations

import dataclasses
import json
import uuid
from pathlib import Path
from typing import Any

import numpy as np
import rerun as rr
import rerun.blueprint as rrb
from numpy.typing import NDArray

from controller import EllipseConstraint
from verification import properties
from verification.catalog import BY_NAME, CATALOG, STATE_PROPERTIES
from verification.files import atomic_target
from verification.panel import Panel
from verification.properties import Verdict, stl
from verification.simulation import Outcome, Trace

#: Units of each property's margin, for the names of its series.
MARGIN_UNITS = {p.name: p.unit for p in CATALOG}

#: Most accepted steps a recording holds. A run that crawls toward the barrier can take 1e5
#: steps within microseconds, and each recorded step costs about 0.6 KB of the file (a row id
#: and two times for each of a dozen entities), so 1000 keep a recording near 0.6 MB.
MAX_STEPS = 1000

_RED, _GREY, _BLUE, _GREEN, _ORANGE = (
    [220, 40, 40],
    [150, 150, 150],
    [60, 120, 230],
    [40, 170, 80],
    [240, 150, 30],
)
_PURPLE, _LIGHT = [150, 80, 200], [200, 200, 200]
#: The colours of axis 1 and axis 2, as the views' titles name them.
_AXES = ([230, 80, 60], [60, 160, 240])
_AXIS_NAMES = ("red", "blue")

#: The share of a run that stopped early its full-length views leave off their scale: the tail
#: the zoomed views and :func:`violation_window` show, where a stop's crawl or blow-up happens.
TAIL = 0.1

#: A view keeps its own scale unless the values beyond the scale of the run before the tail
#: would squeeze that run into less than this share of the plot's height.
LEGIBLE_SHARE = 0.25


def write_recording(
    path: Path,
    trace: Trace,
    verdict: Verdict,
    scenario_json: dict[str, Any],
    panel: Panel,
) -> Path:
    """Write the recording of ``trace`` failing ``verdict`` to ``path`` and return ``path``.

    The margin view plots ``Verdict.series``: a trace property's is computed again from
    ``trace`` when the verdict comes without it; a state property's (with
    ``Verdict.series_time``) must come with the verdict, as :func:`properties.check_states`
    returns it. ``panel`` is what the verdict panel says.
    """
    verdict = properties.with_series(trace, verdict)
    with atomic_target(path, suffix=".rrd") as temporary:
        _write(temporary, trace, verdict, scenario_json, panel)
    return path


def _kept(count: int, worst: int, limit: int) -> NDArray[np.intp]:
    """Indices of the steps :func:`thinned` keeps out of ``count``."""
    if count <= limit:
        return np.arange(count)
    tail = limit // 10
    return np.unique(
        np.concatenate(
            (
                np.linspace(0, count - 1, limit - 3 * tail).astype(int),
                np.arange(count - tail, count),
                np.arange(max(0, worst - tail), min(count, worst + tail)),
            )
        )
    )


def _worst_step(trace: Trace, verdict: Verdict) -> int:
    """The step of the violation: the first at its time, or the one with the least margin.

    The least margin decides where several steps share that time (a run in the gap coordinates
    can take many at one time in a bounce or the last approach).
    """
    moment = _violation_time(trace, verdict)
    low = int(np.searchsorted(trace.t, moment, side="left"))
    high = int(np.searchsorted(trace.t, moment, side="right"))
    series = verdict.series
    if high - low > 1 and series is not None and len(series) == len(trace.t):
        return low + int(np.argmin(series[low:high]))
    return min(low, len(trace.t) - 1)


def _thin(trace: Trace, verdict: Verdict, keep: NDArray[np.intp]) -> tuple[Trace, Verdict]:
    count = len(trace.t)
    if len(keep) == count:
        return trace, verdict
    arrays = {
        f.name: getattr(trace, f.name)[keep]
        for f in dataclasses.fields(trace)
        if isinstance(getattr(trace, f.name), np.ndarray) and len(getattr(trace, f.name)) == count
    }
    series = verdict.series
    if series is not None and verdict.series_time is None and len(series) == count:
        verdict = dataclasses.replace(verdict, series=series[keep])
    return dataclasses.replace(trace, **arrays), verdict


def thinned(trace: Trace, verdict: Verdict, limit: int = MAX_STEPS) -> tuple[Trace, Verdict]:
    """The trace (and the verdict's margin series) at no more than about ``limit`` steps.

    Keeps evenly spaced steps, the first and the last ``limit // 10`` (where a run that stops
    early does its crawling) and the ``limit // 10`` around the violation.
    """
    return _thin(trace, verdict, _kept(len(trace.t), _worst_step(trace, verdict), limit))


def _violation_time(trace: Trace, verdict: Verdict) -> float:
    """When the violation happened: the verdict's time, or a state property's worst sample's."""
    if np.isfinite(verdict.time):
        return float(verdict.time)
    if verdict.series is not None and verdict.series_time is not None and len(verdict.series):
        return float(verdict.series_time[int(np.argmin(verdict.series))])
    return float(trace.t[-1])


def violation_window(trace: Trace, moment: float) -> tuple[float, float]:
    """The window of ``sim_time`` around ``moment`` the time panel selects and views zoom to.

    A twentieth of the run on either side, cut to the run; at an end of the run, a tenth of it
    on the one side there is.
    """
    start, end = float(trace.t[0]), float(trace.t[-1])
    half = max(0.05 * (end - start), 1e-9)
    low = max(start, min(moment - half, end - 2 * half))
    high = min(end, max(moment + half, start + 2 * half))
    return low, high


@dataclasses.dataclass(frozen=True)
class Scale:
    """A view's vertical range, and where its values first leave it (``None``: they do not)."""

    low: float
    high: float
    leaves_at: float | None
    leaves_up: bool
    extreme: float


def readable_range(
    t: NDArray[np.float64], values: NDArray[np.float64], stopped_early: bool
) -> Scale | None:
    """The range a full-length view of ``values`` is drawn on, or ``None`` to fit them all.

    A run that reached its horizon is drawn whole. One that stopped early (at the barrier, a
    blow-up) is drawn at the range of its finite values before the last :data:`TAIL` of its
    duration, padded by a twentieth, when fitting them all would squeeze that part into less
    than :data:`LEGIBLE_SHARE` of the height. ``leaves_at`` is the first time after which a
    value lies off that range, ``extreme`` the farthest value (infinite ones included).
    """
    table = np.asarray(values, float).reshape(len(t), -1)
    start, end = float(t[0]), float(t[-1])
    before = t < end - TAIL * (end - start)
    early = table[before]
    early = early[np.isfinite(early)]
    if not stopped_early or not early.size:
        return None
    low, high = float(early.min()), float(early.max())
    pad = 0.05 * (high - low) or 0.05 * max(abs(high), 1e-12)
    low, high = low - pad, high + pad
    finite = table[np.isfinite(table)]
    whole = float(finite.max() - finite.min()) if finite.size else 0.0
    outside = (table < low) | (table > high)
    beyond = np.isinf(table).any() or whole * LEGIBLE_SHARE > high - low
    if not beyond or not outside.any():
        return None
    row = int(np.argmax(outside.any(axis=1)))
    magnitude = np.where(np.isnan(table), -np.inf, np.abs(table))
    extreme = float(table.flat[int(np.argmax(magnitude))])
    return Scale(low, high, float(t[row]), bool((table[row] > high).any()), extreme)


def task_space(ellipse: bool) -> str:
    """The task space view's title, naming what its colours show."""
    region = ", region (41) green" if ellipse else ""
    return f"task space (y up): limits kc(t) grey{region}, reference red, hand blue"


def _title(base: str, scale: Scale | None) -> str:
    """A view's title, with where its values leave the drawn range when they do."""
    if scale is None or scale.leaves_at is None:
        return base
    return f"{base}; off scale from {scale.leaves_at:.4g} s"


def _scaled(scale: Scale | None) -> dict[str, Any]:
    """The view arguments drawing ``scale``'s range (none: the viewer fits the data)."""
    if scale is None:
        return {}
    return {"axis_y": rrb.ScalarAxis(range=(scale.low, scale.high), zoom_lock=False)}


class _PausedTimePanel(rrb.TimePanel):
    """The time panel, paused: a recording opens still, not playing from the start.

    The Python blueprint API of some Rerun releases has no ``play_state`` argument while the
    viewer still reads the component, so it is logged beside the others under its descriptor.
    """

    def _log_to_stream(self, stream: rr.RecordingStream) -> None:
        descriptor = rr.ComponentDescriptor(
            "TimePanelBlueprint:play_state",
            archetype="rerun.blueprint.archetypes.TimePanelBlueprint",
            component_type="rerun.blueprint.components.PlayState",
        )
        paused = rrb.components.PlayStateBatch("paused").described(descriptor)
        panel = rrb.archetypes.TimePanelBlueprint(
            state=self.state,
            timeline=self.timeline,
            playback_speed=self.playback_speed,
            fps=self.fps,
            loop_mode=self.loop_mode,
            time_selection=self.time_selection,
        )
        stream.log(self.blueprint_path(), [*panel.as_component_batches(), paused])


def _seconds(value: float) -> rr.TimeRangeBoundary:
    return rr.TimeRangeBoundary.absolute(seconds=value)


def _blueprint(
    name: str,
    spans: tuple[tuple[float, float], tuple[float, float]],
    scales: dict[str, Scale | None],
    *,
    at_end: bool,
    ellipse: bool,
    torque_limit: tuple[float, float] | None = None,
) -> rrb.Blueprint:
    """The layout: verdict and task space, the margin and ``xi`` (full and zoomed), per axis.

    ``spans`` are the run's and the violation window's times; ``scales`` the drawn range of
    each full-length view of signals (:func:`readable_range`); ``ellipse`` whether the stated
    region is the ellipse (41); ``torque_limit`` the actuators' (the torque view then shows the
    commanded and the applied torque). No view shows a legend (they
    cover the data): titles name the series, the verdict panel's table the colours. Each time
    axis reaches 8 % past its end, so the last tick's label is not cut.

    The viewer opens paused at the start of a looped selection, or at the end of the run when
    nothing loops; the blueprint cannot place the time cursor otherwise. So a violation at the
    end of the run (a stop at the barrier, a blow-up) is shown with the selection unlooped and
    the cursor on it; any other loops over the window, paused just before the violation.
    """
    (start, end), (low, high) = spans
    pad = 0.05 * (high - low)
    hidden = rrb.PlotLegend(visible=False)
    zoomed: dict[str, Any] = {
        "time_ranges": rr.VisibleTimeRange(
            "sim_time", start=_seconds(low), end=_seconds(high + pad)
        ),
        "axis_x": rrb.TimeAxis(view_range=rr.TimeRange(_seconds(low), _seconds(high + pad))),
        "plot_legend": hidden,
    }
    whole = rr.TimeRange(_seconds(start), _seconds(end + 0.08 * (end - start)))
    full: dict[str, Any] = {"axis_x": rrb.TimeAxis(view_range=whole), "plot_legend": hidden}

    def view(title: str, contents: str, key: str = "") -> rrb.TimeSeriesView:
        scale = scales.get(key)
        return rrb.TimeSeriesView(
            name=_title(title, scale), contents=contents, **full, **_scaled(scale)
        )

    signals = rrb.Vertical(
        view(f"{name} margin; 0 is the bound", "margin/**", "margin"),
        rrb.TimeSeriesView(
            name=f"{name} margin, around the violation", contents="margin/**", **zoomed
        ),
        view("xi [1] between -1 and +1", "signals/xi/**"),
        rrb.TimeSeriesView(name="xi, around the violation", contents="signals/xi/**", **zoomed),
    )
    axes = rrb.Vertical(
        *(view(f"z_{i} [m] between -ka_{i} and kb_{i}", f"signals/z/{i}/**") for i in (1, 2)),
        view("theta_hat, true masses thin [kg]", "signals/theta_hat/**", "theta_hat"),
        view(
            "tau [N m]"
            if torque_limit is None
            else f"tau [N m], thin: applied within +-({torque_limit[0]:g}, {torque_limit[1]:g})",
            "signals/tau/**",
            "tau",
        ),
        view("V1 (purple), V2 (white) [1]", "signals/V/**", "V"),
    )
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(
                rrb.TextDocumentView(name="verdict", contents="verdict"),
                rrb.Spatial2DView(name=task_space(ellipse), contents="world/**"),
                row_shares=[5, 2],
            ),
            signals,
            axes,
            column_shares=[5, 4, 4],
        ),
        rrb.BlueprintPanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
        _PausedTimePanel(
            timeline="sim_time",
            state="collapsed",
            loop_mode="off" if at_end else "selection",
            time_selection=rrb.components.AbsoluteTimeRange(round(low * 1e9), round(high * 1e9)),
        ),
        auto_views=False,
    )


def _verdict_text(trace: Trace, verdict: Verdict, panel: Panel, at: tuple[float, int]) -> str:
    """The Markdown of the verdict panel; ``at`` is the violation's time and step number."""
    moment, step = at
    k = _worst_step(trace, verdict)
    robot = trace.scenario.robot
    if verdict.requirement is not None:
        unit = stl.as_property(verdict.requirement).unit
    else:
        unit = MARGIN_UNITS.get(verdict.name) or getattr(BY_NAME.get(verdict.name), "unit", "1")
    state = verdict.name in STATE_PROPERTIES
    when = f"t = {moment:.10g} s" + (" (a sampled state)" if state else f" (step {step})")
    stopped = trace.status.outcome is Outcome.BARRIER_REACHED and moment >= trace.t[-1]
    stop = (
        ", the stop at the bound: the last step's distance to it, given a minus sign "
        "(-1e-300 for any distance below 1e-300)"
        if stopped and verdict.name in ("barrier", "constraint")
        else ""
    )
    kind = f"**{panel.kind}**: " if panel.kind else ""
    lines = [
        f"# {panel.headline}",
        f"**{verdict.name}**: {panel.claim}. Design `{panel.design}`, law `{panel.law}`.",
        "",
        f"{kind}{panel.what_happened}",
        "",
        f"The run: {trace.status}.",
        "",
        f"Margin **{verdict.margin:.4g}** [{unit}] ({verdict.detail}) at {when}{stop}.",
        "",
        f"- *is it a numerical artifact?* {panel.confirmation}",
        f"- *is the fast path faithful?* {panel.faithfulness}",
        "",
        f"| at t = {moment:.6g} s{' (trajectory)' if state else ''} "
        f"| axis 1 ({_AXIS_NAMES[0]}) | axis 2 ({_AXIS_NAMES[1]}) |",
        "|---|---|---|",
        f"| true mass m_i [kg] | {robot.m1:.4g} | {robot.m2:.4g} |",
        f"| theta_hat_i [kg] | {trace.theta_hat[k, 0]:.4g} | {trace.theta_hat[k, 1]:.4g} |",
        f"| xi_i [1] | {trace.xi[k, 0]:.10g} | {trace.xi[k, 1]:.10g} |",
        f"| z_i [m] | {trace.z[k, 0]:.4g} | {trace.z[k, 1]:.4g} |",
        "",
        "**Changes from the base scenario:** "
        + ("; ".join(f"`{change}`" for change in panel.changes) or "none, the base scenario"),
    ]
    if state:
        lines += [
            "",
            "The sampled state is not on the trajectory shown: the margin view has one point "
            "per sampled state.",
        ]
    return "\n".join(lines) + "\n"


def _times(t: NDArray[np.float64], steps: NDArray[np.intp]) -> list[rr.TimeColumn]:
    """The ``sim_time`` (whole nanoseconds) and ``step`` columns of rows at ``t``."""
    nanoseconds = np.round(np.asarray(t) * 1e9).astype(np.int64).astype("timedelta64[ns]")
    return [
        rr.TimeColumn("sim_time", duration=nanoseconds),
        rr.TimeColumn("step", sequence=np.asarray(steps, np.int64)),
    ]


def _lines(
    rec: rr.RecordingStream,
    path: str,
    times: list[rr.TimeColumn],
    values: NDArray[np.float64],
    names: list[str],
    colors: list[list[int]],
    width: float = 1.5,
) -> None:
    """Time series drawn as lines, one per column of ``values``, on one entity.

    One entity holds several series so that the rows share their time columns and row ids,
    which dominate the size of a file.
    """
    rec.log(path, rr.SeriesLines(names=names, colors=colors, widths=width), static=True)
    table = np.asarray(values, float).reshape(len(values), -1)
    table = np.where(np.isfinite(table), table, np.nan)  # a gap: no plot reaches infinity
    rec.send_columns(path, indexes=times, columns=rr.Scalars.columns(scalars=table))


def _off_scale(
    rec: rr.RecordingStream,
    path: str,
    trace: Trace,
    steps: NDArray[np.intp],
    scale: Scale,
) -> None:
    """A triangle at the edge of ``scale``'s range where its values leave it."""
    assert scale.leaves_at is not None
    row = int(np.searchsorted(trace.t, scale.leaves_at))
    rec.log(
        path,
        rr.SeriesPoints(
            names=f"off scale from t = {scale.leaves_at:.4g} s",
            colors=[255, 0, 255],
            markers="up" if scale.leaves_up else "down",
            marker_sizes=8.0,
        ),
        static=True,
    )
    edge = scale.high if scale.leaves_up else scale.low
    rec.send_columns(
        path,
        indexes=_times(trace.t[row : row + 1], steps[row : row + 1]),
        columns=rr.Scalars.columns(scalars=[edge]),
    )


def _mark(
    rec: rr.RecordingStream,
    path: str,
    at: list[rr.TimeColumn],
    value: float,
    label: str,
    color: list[int],
) -> None:
    """A cross at the violation, in a time-series view, named after it."""
    rec.log(
        path,
        rr.SeriesPoints(names=label, colors=color, markers="cross", marker_sizes=8.0),
        static=True,
    )
    rec.send_columns(path, indexes=at, columns=rr.Scalars.columns(scalars=[value]))


def _world(
    rec: rr.RecordingStream,
    trace: Trace,
    times: list[rr.TimeColumn],
    mark: tuple[int, str, list[int]],
) -> None:
    """The task space, y up: arm, hand, reference, limits, region, paths, violating point."""
    rec.log("world", rr.Transform3D(scale=[1.0, -1.0, 1.0]), static=True)
    robot = trace.scenario.robot
    base = np.broadcast_to(np.asarray(robot.base), trace.x.shape)
    elbow = base + robot.l1 * np.column_stack((np.cos(trace.q[:, 0]), np.sin(trace.q[:, 0])))
    arm = np.stack((base, elbow, trace.x), axis=1)
    rec.log("world/arm", rr.LineStrips2D.from_fields(colors=_GREY, radii=0.004), static=True)
    rec.send_columns("world/arm", indexes=times, columns=rr.LineStrips2D.columns(strips=arm))
    rec.log(
        "world/hand_and_reference",
        rr.Points2D.from_fields(colors=[_BLUE, _RED], radii=[0.006, 0.005]),
        static=True,
    )
    rec.send_columns(
        "world/hand_and_reference",
        indexes=times,
        columns=rr.Points2D.columns(positions=np.stack((trace.x, trace.xd), axis=1)).partition(
            np.full(len(trace.t), 2)
        ),
    )
    rec.log(
        "world/limits",
        rr.Boxes2D.from_fields(
            centers=[[0.0, 0.0]], colors=_GREY, labels="limits |x_i| < kc_i(t)", show_labels=False
        ),
        static=True,
    )
    rec.send_columns("world/limits", indexes=times, columns=rr.Boxes2D.columns(half_sizes=trace.kc))
    constraint = trace.scenario.constraint
    if isinstance(constraint, EllipseConstraint):
        angle = np.linspace(0, 2 * np.pi, 200)
        outline = np.column_stack(
            (constraint.semi_axes[0] * np.cos(angle), constraint.semi_axes[1] * np.sin(angle))
        )
        rec.log(
            "world/region",
            rr.LineStrips2D(
                [outline],
                colors=_GREEN,
                radii=0.0015,
                labels="stated region: ellipse (41)",
                show_labels=False,
            ),
            static=True,
        )
    rec.log(
        "world/path",
        rr.LineStrips2D([trace.x], colors=_BLUE, radii=0.001, labels="path", show_labels=False),
        static=True,
    )
    rec.log(
        "world/desired_path",
        rr.LineStrips2D(
            [trace.xd], colors=_RED, radii=0.001, labels="reference", show_labels=False
        ),
        static=True,
    )
    k, label, color = mark
    if label:
        rec.log(
            "world/violation",
            rr.Points2D([trace.x[k]], colors=color, radii=0.008, labels=label, show_labels=True),
            static=True,
        )


def _write(
    path: Path, trace: Trace, verdict: Verdict, scenario_json: dict[str, Any], panel: Panel
) -> None:
    keep = _kept(len(trace.t), _worst_step(trace, verdict), MAX_STEPS)
    trace, verdict = _thin(trace, verdict, keep)
    moment = _violation_time(trace, verdict)
    window = violation_window(trace, moment)
    state = verdict.name in STATE_PROPERTIES
    k = _worst_step(trace, verdict)

    rec = rr.RecordingStream("blf-harness", recording_id=str(uuid.uuid4()))
    rec.save(path)
    rec.send_recording_name(f"{verdict.name} counterexample ({panel.outcome})")
    rec.send_property(
        "counterexample",
        rr.AnyValues(
            property=verdict.name,
            outcome=panel.outcome,
            kind=panel.kind,
            margin=verdict.margin,
            time=verdict.time,
            violation_time=moment,
            detail=verdict.detail,
            status=str(trace.status),
            scenario=json.dumps(scenario_json),
        ),
    )
    at_end = k == len(trace.t) - 1
    early = not trace.status.completed
    scales = {
        "theta_hat": readable_range(trace.t, trace.theta_hat, early),
        "tau": readable_range(trace.t, trace.tau, early),
        "V": readable_range(trace.t, np.column_stack((trace.V1, trace.V2)), early),
    }
    series = verdict.series
    if series is not None and verdict.series_time is None and len(series) == len(trace.t):
        scales["margin"] = readable_range(trace.t, series, early)
    spans = ((float(trace.t[0]), float(trace.t[-1])), window)
    ellipse = isinstance(trace.scenario.constraint, EllipseConstraint)
    limit = trace.scenario.torque_limit
    rec.send_blueprint(
        _blueprint(verdict.name, spans, scales, at_end=at_end, ellipse=ellipse, torque_limit=limit)
    )
    text = _verdict_text(trace, verdict, panel, (moment, int(keep[k])))
    rec.log("verdict", rr.TextDocument(text, media_type="text/markdown"), static=True)
    times = _times(trace.t, keep)
    ends = _times(trace.t[[0, -1]], keep[[0, -1]])
    at = _times(trace.t[k : k + 1], keep[k : k + 1])
    confirmed = panel.outcome == "confirmed"
    color = [255, 0, 255] if confirmed else _ORANGE
    what = "violation" if confirmed else f"{panel.outcome} violation"
    label = f"{what}, t = {moment:.6g} s"
    _world(rec, trace, times, (k, "" if state else label, color))

    robot = trace.scenario.robot
    for i in (0, 1):
        axis = i + 1
        _lines(rec, f"signals/xi/{axis}", times, trace.xi[:, i], [f"xi_{axis} [1]"], [_AXES[i]])
        _lines(
            rec,
            f"signals/z/{axis}",
            times,
            np.column_stack((trace.z[:, i], trace.kb[:, i], -trace.ka[:, i])),
            [f"z_{axis} [m]", f"kb_{axis} [m]", f"-ka_{axis} [m]"],
            [_AXES[i], _GREY, _GREY],
        )
        if not state:
            _mark(rec, f"signals/z/{axis}/violation", at, float(trace.z[k, i]), label, color)
    _lines(rec, "signals/xi/bounds", ends, np.array([[1.0, -1.0]] * 2), ["+1", "-1"], [_GREY] * 2)
    if not state:
        worst = int(np.argmax(np.abs(trace.xi[k])))
        _mark(rec, "signals/xi/violation", at, float(trace.xi[k, worst]), label, color)
    _lines(
        rec,
        "signals/theta_hat",
        times,
        trace.theta_hat,
        ["theta_hat_1 [kg]", "theta_hat_2 [kg]"],
        list(_AXES),
    )
    _lines(
        rec,
        "signals/theta_hat/true",
        ends,
        np.array([[robot.m1, robot.m2]] * 2),
        ["m_1 (true) [kg]", "m_2 (true) [kg]"],
        list(_AXES),
        0.75,
    )
    _lines(rec, "signals/tau", times, trace.tau, ["tau_1 [N m]", "tau_2 [N m]"], list(_AXES))
    if limit is not None:
        applied = ["tau_1 applied [N m]", "tau_2 applied [N m]"]
        _lines(rec, "signals/tau/applied", times, trace.tau_applied, applied, list(_AXES), 0.75)
    _lines(rec, "signals/V/V1", times, trace.V1, ["V1 [1]"], [_PURPLE])
    _lines(rec, "signals/V/V2", times, trace.V2, ["V2 [1]"], [_LIGHT])
    _margin(rec, trace, verdict, keep, (at, label, color))
    paths = {"theta_hat": "signals/theta_hat", "tau": "signals/tau", "V": "signals/V"}
    for key, scale in scales.items():
        if scale is not None and scale.leaves_at is not None:
            _off_scale(rec, f"{paths.get(key, 'margin')}/off_scale", trace, keep, scale)
    _events(rec, trace, verdict, keep, (moment, label))
    rec.flush()
    rec.disconnect()


def _margin(
    rec: rr.RecordingStream,
    trace: Trace,
    verdict: Verdict,
    steps: NDArray[np.intp],
    mark: tuple[list[rr.TimeColumn], str, list[int]],
) -> None:
    """The margin: a line over the trace, or one point per sampled state; the bound; the mark.

    ``steps`` are the recorded steps' numbers; ``mark`` the violation's time columns (for a
    trace property), label and colour. A state property's points and mark stand at the sampled
    times, on the ``step`` timeline at the step of the trace nearest each.
    """
    name = f"{verdict.name} margin [{MARGIN_UNITS.get(verdict.name, '1')}]"
    path = f"margin/{verdict.name}"
    series = verdict.series
    at, label, color = mark
    if series is None or not len(series):
        return
    values = np.asarray(series, float)
    if verdict.series_time is not None:
        sampled = np.asarray(verdict.series_time, float)
        nearest = steps[np.searchsorted(trace.t, sampled).clip(0, len(trace.t) - 1)]
        rec.log(
            path,
            rr.SeriesPoints(names=name, colors=_BLUE, markers="circle", marker_sizes=4.0),
            static=True,
        )
        order = np.argsort(sampled, kind="stable")
        rec.send_columns(
            path,
            indexes=_times(sampled[order], nearest[order]),
            columns=rr.Scalars.columns(scalars=values[order]),
        )
        worst = int(np.argmin(values))
        at = _times(sampled[worst : worst + 1], nearest[worst : worst + 1])
    elif len(values) == len(trace.t):
        _lines(rec, path, _times(trace.t, steps), values, [name], [_BLUE])
    else:
        return
    ends = _times(trace.t[[0, -1]], steps[[0, -1]])
    _lines(rec, "margin/zero", ends, np.zeros(2), ["0, the bound"], [_GREY])
    _mark(rec, "margin/violation", at, float(np.min(values)), label, color)


def _events(
    rec: rr.RecordingStream,
    trace: Trace,
    verdict: Verdict,
    steps: NDArray[np.intp],
    violation: tuple[float, str],
) -> None:
    """The violation and the end of the run as text-log rows, at their times."""
    moment, label = violation
    moments = np.array([moment, float(trace.t[-1])])
    nearest = steps[np.searchsorted(trace.t, moments).clip(0, len(trace.t) - 1)]
    rec.send_columns(
        "events",
        indexes=_times(moments, nearest),
        columns=rr.TextLog.columns(
            text=[f"{label}: {verdict.detail}", f"run ended: {trace.status}"],
            level=["ERROR", "INFO"],
        ),
    )
