"""Recording: a counterexample as a Rerun ``.rrd`` file a person can open and inspect.

The file holds, on a ``sim_time`` timeline, the arm moving, the region and the moving limits,
the reference, ``xi``, ``z`` between ``-ka`` and ``kb``, ``V1``, ``V2``, ``theta_hat``, ``tau`` and
the failing property's margin, a marker at the moment of violation, the scenario as recording
properties, and a blueprint that opens on those views. It is written to a temporary file and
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

from controller import EllipseConstraint
from verification._files import atomic_target
from verification.properties import Verdict
from verification.simulation import Trace


def _series(
    rec: rr.RecordingStream,
    path: str,
    times: list[Any],
    values: np.ndarray,
    name: str,
    color: list[int],
) -> None:
    rec.log(path, rr.SeriesLines(names=name, colors=color, widths=1.5), static=True)
    rec.send_columns(path, indexes=times, columns=rr.Scalars.columns(scalars=values))


def _blueprint() -> rrb.Blueprint:
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Spatial2DView(name="task space", origin="/", contents="world/**"),
            rrb.Vertical(
                rrb.TimeSeriesView(
                    name="margin of the failing property", origin="/", contents="margin/**"
                ),
                rrb.TimeSeriesView(name="xi", origin="/", contents="signals/xi/**"),
                rrb.TimeSeriesView(
                    name="z between -ka and kb", origin="/", contents="signals/z/**"
                ),
                rrb.TimeSeriesView(name="V1, V2", origin="/", contents="signals/V/**"),
            ),
            rrb.Vertical(
                rrb.TimeSeriesView(name="theta_hat", origin="/", contents="signals/theta_hat/**"),
                rrb.TimeSeriesView(name="tau", origin="/", contents="signals/tau/**"),
                rrb.TextLogView(name="events", origin="/", contents="events/**"),
            ),
            column_shares=[3, 3, 2],
        ),
        rrb.TimePanel(timeline="sim_time"),
        collapse_panels=False,
    )


def write_recording(
    path: Path, trace: Trace, verdict: Verdict, scenario_json: dict[str, Any]
) -> Path:
    """Write the recording of ``trace`` failing ``verdict`` to ``path`` and return ``path``."""
    with atomic_target(path, suffix=".rrd") as temporary:
        _write(temporary, trace, verdict, scenario_json)
    return path


#: Most accepted steps a recording holds. A run that crawls toward the barrier can take 1e5
#: steps within microseconds; the viewer shows no more than a few thousand legibly.
MAX_STEPS = 3000


def thinned(trace: Trace, verdict: Verdict, limit: int = MAX_STEPS) -> tuple[Trace, Verdict]:
    """The trace (and the verdict's margin series) at no more than about ``limit`` steps.

    Keeps evenly spaced steps, the first and the last ``limit // 10`` (where a run that stops
    early does its crawling) and the ``limit // 10`` around the violation.
    """
    count = len(trace.t)
    if count <= limit:
        return trace, verdict
    tail = limit // 10
    worst = int(np.searchsorted(trace.t, verdict.time)) if np.isfinite(verdict.time) else 0
    keep = np.unique(
        np.concatenate(
            (
                np.linspace(0, count - 1, limit - 3 * tail).astype(int),
                np.arange(count - tail, count),
                np.arange(max(0, worst - tail), min(count, worst + tail)),
            )
        )
    )
    arrays = {
        f.name: getattr(trace, f.name)[keep]
        for f in dataclasses.fields(trace)
        if isinstance(getattr(trace, f.name), np.ndarray) and len(getattr(trace, f.name)) == count
    }
    series = verdict.series
    if series is not None and len(series) == count:
        verdict = dataclasses.replace(verdict, series=series[keep])
    return dataclasses.replace(trace, **arrays), verdict


def _write(path: Path, trace: Trace, verdict: Verdict, scenario_json: dict[str, Any]) -> None:
    trace, verdict = thinned(trace, verdict)
    rec = rr.RecordingStream("blf-harness", recording_id=str(uuid.uuid4()))
    rec.save(path)
    rec.send_recording_name(f"{verdict.name} counterexample")
    rec.send_property(
        "counterexample",
        rr.AnyValues(
            property=verdict.name,
            margin=verdict.margin,
            time=verdict.time,
            detail=verdict.detail,
            status=str(trace.status),
            scenario=json.dumps(scenario_json),
        ),
    )
    rec.send_blueprint(_blueprint())
    nanoseconds = np.round(trace.t * 1e9).astype(np.int64).astype("timedelta64[ns]")
    times = [rr.TimeColumn("sim_time", duration=nanoseconds)]

    robot = trace.scenario.robot
    base = np.broadcast_to(np.asarray(robot.base), trace.x.shape)
    elbow = base + robot.l1 * np.column_stack((np.cos(trace.q[:, 0]), np.sin(trace.q[:, 0])))
    arm = np.stack((base, elbow, trace.x), axis=1)
    rec.log(
        "world/arm", rr.LineStrips2D.from_fields(colors=[200, 200, 200], radii=0.004), static=True
    )
    rec.send_columns("world/arm", indexes=times, columns=rr.LineStrips2D.columns(strips=arm))
    rec.log("world/hand", rr.Points2D.from_fields(colors=[30, 120, 230], radii=0.005), static=True)
    rec.send_columns("world/hand", indexes=times, columns=rr.Points2D.columns(positions=trace.x))
    rec.log(
        "world/reference", rr.Points2D.from_fields(colors=[220, 40, 40], radii=0.004), static=True
    )
    rec.send_columns(
        "world/reference", indexes=times, columns=rr.Points2D.columns(positions=trace.xd)
    )
    rec.log("world/limits", rr.Boxes2D.from_fields(colors=[120, 120, 120]), static=True)
    rec.send_columns(
        "world/limits",
        indexes=times,
        columns=rr.Boxes2D.columns(centers=np.zeros_like(trace.kc), half_sizes=trace.kc),
    )
    rec.log(
        "world/path", rr.LineStrips2D([trace.x], colors=[30, 120, 230], radii=0.001), static=True
    )
    rec.log(
        "world/desired_path",
        rr.LineStrips2D([trace.xd], colors=[220, 40, 40], radii=0.001),
        static=True,
    )
    constraint = trace.scenario.constraint
    if isinstance(constraint, EllipseConstraint):
        angle = np.linspace(0, 2 * np.pi, 200)
        outline = np.column_stack(
            (constraint.semi_axes[0] * np.cos(angle), constraint.semi_axes[1] * np.sin(angle))
        )
        rec.log(
            "world/region", rr.LineStrips2D([outline], colors=[0, 0, 0], radii=0.0015), static=True
        )

    colors = ([230, 80, 60], [60, 120, 230])
    for i in (0, 1):
        axis = i + 1
        _series(rec, f"signals/xi/{axis}", times, trace.xi[:, i], f"xi_{axis}", colors[i])
        _series(rec, f"signals/z/{axis}/z", times, trace.z[:, i], f"z_{axis}", colors[i])
        _series(rec, f"signals/z/{axis}/kb", times, trace.kb[:, i], f"kb_{axis}", [40, 170, 80])
        _series(rec, f"signals/z/{axis}/-ka", times, -trace.ka[:, i], f"-ka_{axis}", [240, 150, 30])
        _series(
            rec,
            f"signals/theta_hat/{axis}",
            times,
            trace.theta_hat[:, i],
            f"theta_hat_{axis}",
            colors[i],
        )
        _series(rec, f"signals/tau/{axis}", times, trace.tau[:, i], f"tau_{axis}", colors[i])
    _series(rec, "signals/V/V1", times, trace.V1, "V1", [150, 80, 200])
    _series(rec, "signals/V/V2", times, trace.V2, "V2", [40, 40, 40])
    if verdict.series is not None and len(verdict.series) == len(trace.t):
        _series(
            rec,
            f"margin/{verdict.name}",
            times,
            verdict.series,
            f"{verdict.name} margin",
            [200, 0, 0],
        )
    if np.isfinite(verdict.time):
        rec.set_time("sim_time", duration=float(verdict.time))
        rec.log(
            "events",
            rr.TextLog(f"{verdict.name} violated: {verdict.detail}", level=rr.TextLogLevel.ERROR),
        )
    rec.set_time("sim_time", duration=float(trace.t[-1]))
    rec.log("events", rr.TextLog(f"run ended: {trace.status}", level=rr.TextLogLevel.INFO))
    rec.reset_time()
    rec.flush()
    rec.disconnect()
