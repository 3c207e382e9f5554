"""Recordings read back: timelines, the verdict panel, y up, the marks, units, the blueprint."""

from __future__ import annotations

import dataclasses
import json
import math
import shutil
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from helpers import CELLS
from rerun.chunk import RrdReader

from controller import Gains, paper_static
from verification import Trace, catalog, properties, simulate
from verification.cli import main
from verification.panel import Panel, scenario_changes
from verification.properties import Verdict
from verification.rechecks import scenario_to_json
from verification.recordings import (
    INSTALL,
    LEGIBLE_SHARE,
    MAX_STEPS,
    TAIL,
    WIDTH,
    missing_tools,
    readable_range,
    recordings_aside,
    task_space,
    thinned,
    violation_window,
    write_aside,
    write_recording,
)
from verification.scenarios import SampledStates

NANOSECOND = 1e-9


@pytest.fixture(scope="module")
def crawl() -> tuple[Trace, Verdict]:
    """The printed law with almost no damping reaches the barrier at t ~ 2.6 s, a short run."""
    scenario = paper_static(law="paper", gains=Gains(Kv=(1e-3, 1e-3)), horizon=4.0)
    trace = simulate(scenario)
    verdict = properties.check_trace(trace, ("barrier",))["barrier"]
    assert verdict.violated and 2.0 < verdict.time < 3.0, verdict
    return trace, verdict


def panel_for(trace: Trace, name: str, outcome: str = "confirmed", kind: str = "crossed") -> Panel:
    return Panel(
        claim=catalog.CLAIMS[name],
        design="tv-asymmetric-blf",
        law=trace.scenario.law,
        outcome=outcome,
        kind=kind,
        what_happened="|xi_1| reached 1 while tau and theta_hat grew without bound.",
        confirmation="DOP853 at rtol 1e-10 reaches the barrier too",
        faithfulness="agrees: controller/ under Radau reaches it too",
        changes=scenario_changes(
            scenario_to_json(paper_static()), scenario_to_json(trace.scenario)
        ),
    )


def components(path: Path, blueprint: bool = False) -> dict[str, list[dict[str, Any]]]:
    """Every chunk of the recording (or its blueprint) by entity: timelines and components."""
    reader = RrdReader(path)
    store = reader.store(store=reader.blueprints()[0]) if blueprint else reader.store()
    found: dict[str, list[dict[str, Any]]] = {}
    for chunk in store.stream():
        batch = chunk.to_record_batch()
        columns = {n: batch.column(n).to_pylist() for n in batch.schema.names if ":" in n}
        if not blueprint:
            columns.update(
                {
                    n: batch.column(n).cast("int64").to_pylist()
                    for n in chunk.timeline_names
                    if n in batch.schema.names
                }
            )
        entry = {"static": chunk.is_static, "timelines": set(chunk.timeline_names), **columns}
        found.setdefault(chunk.entity_path, []).append(entry)
    return found


def temporal(found: dict[str, list[dict[str, Any]]], path: str) -> dict[str, Any]:
    (chunk,) = [c for c in found[path] if not c["static"]]
    return chunk


def static(found: dict[str, list[dict[str, Any]]], path: str) -> dict[str, Any]:
    """The static components of ``path``."""
    merged: dict[str, Any] = {}
    for chunk in found[path]:
        if chunk["static"]:
            merged.update(chunk)
    return merged


def latest(found: dict[str, list[dict[str, Any]]], path: str) -> dict[str, Any]:
    """Every component of ``path``, the last chunk's where several hold one (the blueprint)."""
    merged: dict[str, Any] = {}
    for chunk in found[path]:
        merged.update(chunk)
    return merged


def only(chunk: dict[str, Any], component: str) -> Any:
    """The one instance of ``component`` in the one row of ``chunk``."""
    (row,) = chunk[component]
    (instance,) = row
    return instance


def seconds(nanoseconds: list[int]) -> np.ndarray:
    return np.array(nanoseconds) * 1e-9


def test_scenario_changes_name_each_changed_field() -> None:
    base = scenario_to_json(paper_static())
    changed = scenario_to_json(
        paper_static(gains=Gains(Kv=(1.0, 0.5)), horizon=12.3456789, theta_hat0=(0.123456, 0.0))
    )
    assert scenario_changes(base, base) == ()
    assert scenario_changes(base, changed) == (
        "theta_hat0: (0, 0) -> (0.1235, 0)",
        "gains.Kv: (1, 1) -> (1, 0.5)",
        "horizon: 30 -> 12.35",
    )
    other = dict(base, constraint={"type": "EllipseConstraint", "semi_axes": [0.2, 0.15]})
    assert scenario_changes(base, other) == (
        "constraint.type: StaticBox -> EllipseConstraint",
        "constraint.half_width: (0.15, 0.15) -> (absent)",
        "constraint.semi_axes: (absent) -> (0.2, 0.15)",
    )


def test_a_panel_refuses_an_unknown_outcome(crawl: tuple[Trace, Verdict]) -> None:
    with pytest.raises(ValueError, match="unknown outcome 'violated'"):
        panel_for(crawl[0], "barrier", outcome="violated")


def test_a_recording_reads_back_with_its_verdict_marks_and_layout(
    crawl: tuple[Trace, Verdict], tmp_path: Path
) -> None:
    trace, verdict = crawl
    path = write_recording(
        tmp_path / "barrier.rrd",
        trace,
        verdict,
        scenario_to_json(trace.scenario),
        panel_for(trace, "barrier"),
    )
    found = components(path)

    # Timelines: sim_time and step on every temporal chunk, never log_time.
    timelines = {t for chunks in found.values() for c in chunks for t in c["timelines"]}
    assert timelines == {"sim_time", "step"}
    for chunks in found.values():
        for chunk in chunks:
            assert chunk["static"] or chunk["timelines"] == {"sim_time", "step"}

    # The verdict panel.
    text = only(static(found, "/verdict"), "TextDocument:text")
    assert only(static(found, "/verdict"), "TextDocument:media_type") == "text/markdown"
    assert text.startswith("# CONFIRMED")
    assert catalog.CLAIMS["barrier"] in text and "`tv-asymmetric-blf`" in text
    assert "**crossed**" in text and "tau and theta_hat grew" in text
    assert f"{verdict.margin:.4g}" in text and f"t = {verdict.time:.10g} s" in text
    k = int(np.argmin(verdict.series))  # the run stops at the barrier: its last step
    assert "| true mass m_i [kg] | 1.5 | 1 |" in text
    assert (
        f"| theta_hat_i [kg] | {trace.theta_hat[k, 0]:.4g} | {trace.theta_hat[k, 1]:.4g} |" in text
    )
    assert "`gains.Kv: (1, 1) -> (0.001, 0.001)`" in text and "`horizon: 30 -> 4`" in text
    assert "DOP853 at rtol 1e-10" in text and "controller/ under Radau" in text

    # y up: the entity the 2-D view shows is flipped in y only.
    assert only(static(found, "/world"), "Transform3D:scale") == [1.0, -1.0, 1.0]
    assert "/world/arm" in found and "/world/limits" in found

    # The violation: a labelled point in the task space, a mark on margin, xi and each z.
    point = static(found, "/world/violation")
    np.testing.assert_allclose(only(point, "Points2D:positions"), trace.x[k], rtol=1e-6)
    assert "violation, t = 2.6" in only(point, "Points2D:labels")
    for mark, value in (
        ("/margin/violation", verdict.margin),
        ("/signals/xi/violation", trace.xi[k, int(np.argmax(np.abs(trace.xi[k])))]),
        ("/signals/z/1/violation", trace.z[k, 0]),
        ("/signals/z/2/violation", trace.z[k, 1]),
    ):
        row = temporal(found, mark)
        assert abs(seconds(row["sim_time"])[0] - verdict.time) <= NANOSECOND, mark
        assert row["step"] == [k] and row["Scalars:scalars"] == [[value]], mark
    margin = temporal(found, "/margin/barrier")
    assert min(v[0] for v in margin["Scalars:scalars"]) == verdict.margin

    # Units in the names of every series.
    names = [
        name
        for path, chunks in found.items()
        for chunk in chunks
        for row in chunk.get("SeriesLines:names", [])
        for name in row
        if "bounds" not in path and "zero" not in path
    ]
    for expected in ("xi_1 [1]", "z_1 [m]", "-ka_2 [m]", "kb_2 [m]", "tau_1 [N m]"):
        assert expected in names
    assert "theta_hat_2 [kg]" in names and "m_1 (true) [kg]" in names
    assert "barrier margin [1]" in names
    assert all("[" in name for name in names), names

    # The blueprint: the views, the zoom and the paused time panel around the violation.
    layout = components(path, blueprint=True)
    views = {
        only(latest(layout, p), "ViewBlueprint:display_name"): only(
            latest(layout, p), "ViewBlueprint:class_identifier"
        )
        for p in layout
        if "ViewBlueprint:class_identifier" in latest(layout, p)
    }
    assert views["verdict"] == "TextDocument" and views[task_space(False)] == "2D"
    assert "region" not in task_space(False) and "region (41) green" in task_space(True)
    for name in ("barrier margin, around the violation", "xi, around the violation"):
        assert views[name] == "TimeSeries", name
    for start in ("barrier margin; 0 is the bound", "xi [1] between", "z_1 [m]", "z_2 [m]"):
        assert any(v.startswith(start) and c == "TimeSeries" for v, c in views.items()), start
    # No view shows a legend (they cover the data); the table names the axes' colours.
    legends = [latest(layout, p) for p in layout if "PlotLegend:visible" in latest(layout, p)]
    assert len(legends) == 9 and all(only(c, "PlotLegend:visible") is False for c in legends)
    assert "| axis 1 (red) | axis 2 (blue) |" in text
    panel = latest(layout, "/time_panel")
    assert only(panel, "TimePanelBlueprint:play_state") == 1  # PlayState.Paused
    # At the end of the run: unlooped, so that the viewer opens with the cursor on it.
    assert only(panel, "TimePanelBlueprint:loop_mode") == 1  # LoopMode.Off
    assert only(panel, "TimePanelBlueprint:timeline") == "sim_time"
    selection = only(panel, "TimePanelBlueprint:time_selection")
    assert selection["min"] <= round(verdict.time * 1e9) <= selection["max"]
    assert selection["max"] - selection["min"] < 0.2 * trace.t[-1] * 1e9
    ranges = [p for p in layout if "VisibleTimeRanges:ranges" in latest(layout, p)]
    assert len(ranges) == 2  # the zoomed margin and xi views
    assert not list(tmp_path.glob(".*")), "temporary files left behind"


def test_a_blow_up_is_drawn_at_the_scale_of_the_run_before_it() -> None:
    """Flat at +-1 up to 95 % of the run, then to 1e6 and infinity: drawn at +-1.1."""
    t = np.linspace(0.0, 1.0, 101)
    values = np.column_stack((np.sin(8 * t), np.cos(8 * t)))
    values[96:, 0] = np.geomspace(10.0, 1e6, 5)
    values[100, 1] = -np.inf
    scale = readable_range(t, values, stopped_early=True)
    assert scale is not None
    before = values[t < 1.0 - TAIL]
    pad = 0.05 * (before.max() - before.min())
    assert scale.low == pytest.approx(before.min() - pad)
    assert scale.high == pytest.approx(before.max() + pad)
    assert scale.leaves_at == t[96] and scale.leaves_up and scale.extreme == -np.inf
    # A run that reached its horizon is drawn whole, whatever it did.
    assert readable_range(t, values, stopped_early=False) is None
    # So is one whose whole span is within 1 / LEGIBLE_SHARE of the earlier padded span, 2.2.
    assert LEGIBLE_SHARE == 0.25
    mild = np.column_stack((np.sin(8 * t), np.cos(8 * t)))
    mild[96:, 0] = 3.7  # whole span 4.7 < 4 x 2.2
    assert readable_range(t, mild, stopped_early=True) is None
    mild[96:, 0] = 9.0  # whole span 10 > 4 x 2.2
    assert readable_range(t, mild, stopped_early=True) is not None


def test_a_run_that_stops_early_marks_where_its_signals_leave_the_scale(
    crawl: tuple[Trace, Verdict], tmp_path: Path
) -> None:
    """The crawl's estimates, torque and energy blow up at the barrier: each view is drawn at
    the scale of the run before its last tenth, a triangle at the edge marks where it is left,
    and nothing infinite reaches a plot."""
    trace, verdict = crawl
    path = write_recording(tmp_path / "b.rrd", trace, verdict, {}, panel_for(trace, "barrier"))
    found, layout = components(path), components(path, blueprint=True)
    shown, _ = thinned(trace, verdict)
    titles = [
        only(latest(layout, p), "ViewBlueprint:display_name")
        for p in layout
        if "ViewBlueprint:display_name" in latest(layout, p)
    ]
    for key, values, prefix in (
        ("tau", shown.tau, "tau [N m]"),
        ("theta_hat", shown.theta_hat, "theta_hat"),
    ):
        scale = readable_range(shown.t, values, stopped_early=True)
        assert scale is not None and scale.leaves_at is not None, key
        (title,) = [name for name in titles if name.startswith(prefix)]
        assert title.endswith(f"off scale from {scale.leaves_at:.4g} s"), title
        mark = temporal(found, f"/signals/{key}/off_scale")
        assert mark["Scalars:scalars"] == [[scale.high if scale.leaves_up else scale.low]]
        assert abs(seconds(mark["sim_time"])[0] - scale.leaves_at) <= NANOSECOND
    ranges = [
        only(latest(layout, p), "ScalarAxis:range")
        for p in layout
        if "ScalarAxis:range" in latest(layout, p)
    ]
    assert ranges, "no view was given a readable range"
    for entity, chunks in found.items():
        for chunk in chunks:
            for row in chunk.get("Scalars:scalars", []):
                assert not np.isinf(row).any(), entity


def test_a_violation_before_the_end_loops_over_its_window(
    crawl: tuple[Trace, Verdict], tmp_path: Path
) -> None:
    """A hand-made verdict at mid-run: the selection loops, the marks stand at its time."""
    trace, verdict = crawl
    k = len(trace.t) // 2
    middle = dataclasses.replace(verdict, time=float(trace.t[k]), margin=-0.5)
    path = write_recording(tmp_path / "m.rrd", trace, middle, {}, panel_for(trace, "barrier"))
    found = components(path)
    assert temporal(found, "/signals/xi/violation")["step"] == [k]
    panel = latest(components(path, blueprint=True), "/time_panel")
    assert only(panel, "TimePanelBlueprint:loop_mode") == 2  # LoopMode.Selection
    selection = only(panel, "TimePanelBlueprint:time_selection")
    assert selection["min"] < round(trace.t[k] * 1e9) < selection["max"]


@pytest.mark.parametrize(
    ("outcome", "headline"),
    [
        ("confirmed", "# CONFIRMED"),
        ("spurious", "# SPURIOUS"),
        ("unresolvable", "# UNRESOLVABLE"),
        ("inconclusive", "# INCONCLUSIVE"),
        ("disagreement", "# HARNESS DEFECT"),
    ],
)
def test_each_outcome_has_its_own_headline(
    crawl: tuple[Trace, Verdict], tmp_path: Path, outcome: str, headline: str
) -> None:
    trace, verdict = crawl
    path = write_recording(
        tmp_path / "o.rrd", trace, verdict, {}, panel_for(trace, "barrier", outcome=outcome)
    )
    text = only(static(components(path), "/verdict"), "TextDocument:text")
    assert text.splitlines()[0].startswith(headline)


def test_a_trace_verdict_without_its_series_still_fills_the_margin_view(
    crawl: tuple[Trace, Verdict], tmp_path: Path
) -> None:
    trace, verdict = crawl
    bare = dataclasses.replace(verdict, series=None)
    path = write_recording(tmp_path / "b.rrd", trace, bare, {}, panel_for(trace, "barrier"))
    values = [v[0] for v in temporal(components(path), "/margin/barrier")["Scalars:scalars"]]
    assert verdict.series is not None
    np.testing.assert_array_equal(values, thinned(trace, verdict)[1].series)


def test_a_spurious_result_does_not_read_like_a_confirmed_one(
    crawl: tuple[Trace, Verdict], tmp_path: Path
) -> None:
    trace, verdict = crawl
    panel = panel_for(trace, "barrier", outcome="spurious", kind="reached within round-off")
    path = write_recording(tmp_path / "s.rrd", trace, verdict, {}, panel)
    found = components(path)
    text = only(static(found, "/verdict"), "TextDocument:text")
    assert text.startswith("# SPURIOUS") and "CONFIRMED" not in text
    assert "not a violation" in text.splitlines()[0]
    assert only(static(found, "/world/violation"), "Points2D:labels").startswith("spurious")
    assert only(static(found, "/margin/violation"), "SeriesPoints:names").startswith("spurious")


def test_a_state_property_fills_its_margin_view(
    crawl: tuple[Trace, Verdict], tmp_path: Path
) -> None:
    """One point per sampled state, at its time, the worst marked; the sampled states here are
    states of the trace itself."""
    trace, _ = crawl
    picked = np.array([5, 150, 300, 450])
    states = SampledStates(
        trace.t[picked], np.column_stack((trace.q, trace.qdot, trace.theta_hat))[picked]
    )
    for name in ("alpha_c1", "proof_steps"):
        verdict = properties.check_states(trace.scenario, states, (name,))[name]
        assert verdict.series is not None and verdict.series_time is not None
        assert len(verdict.series) == len(picked) and verdict.margin == np.min(verdict.series)
        np.testing.assert_array_equal(verdict.series_time, states.t)
        path = write_recording(
            tmp_path / f"{name}.rrd", trace, verdict, {}, panel_for(trace, name, kind="")
        )
        found = components(path)
        points = temporal(found, f"/margin/{name}")
        np.testing.assert_allclose(seconds(points["sim_time"]), states.t, atol=NANOSECOND)
        np.testing.assert_array_equal([v[0] for v in points["Scalars:scalars"]], verdict.series)
        mark = temporal(found, "/margin/violation")
        worst = int(np.argmin(verdict.series))
        assert abs(seconds(mark["sim_time"])[0] - states.t[worst]) <= NANOSECOND
        text = only(static(found, "/verdict"), "TextDocument:text")
        assert "one point per sampled state" in text
        assert "/world/violation" not in found  # the sampled state is not on the trajectory


def test_a_long_run_is_thinned_with_its_step_numbers_and_stays_small(
    crawl: tuple[Trace, Verdict], tmp_path: Path
) -> None:
    """Eight times the steps (each interval split in eight, signals interpolated linearly)."""
    trace, _ = crawl
    fine = np.linspace(0.0, len(trace.t) - 1.0, 8 * (len(trace.t) - 1) + 1)
    count = len(trace.t)

    def finer(values: np.ndarray) -> np.ndarray:
        flat = values.reshape(count, -1)
        columns = [np.interp(fine, np.arange(count), flat[:, j]) for j in range(flat.shape[1])]
        return np.column_stack(columns).reshape((len(fine), *values.shape[1:]))

    arrays = {
        f.name: finer(getattr(trace, f.name))
        for f in dataclasses.fields(trace)
        if isinstance(getattr(trace, f.name), np.ndarray) and len(getattr(trace, f.name)) == count
    }
    long = dataclasses.replace(trace, **arrays)
    assert len(long.t) > MAX_STEPS
    long_verdict = properties.check_trace(long, ("barrier",))["barrier"]
    path = write_recording(
        tmp_path / "long.rrd", long, long_verdict, {}, panel_for(long, "barrier")
    )
    assert path.stat().st_size < 1_000_000
    steps = temporal(components(path), "/signals/xi/1")["step"]
    assert len(steps) <= MAX_STEPS and steps[0] == 0 and steps[-1] == len(long.t) - 1
    assert np.all(np.diff(steps) > 0)
    assert int(np.searchsorted(long.t, long_verdict.time)) in steps


def test_the_window_holds_the_violation_inside_the_run(crawl: tuple[Trace, Verdict]) -> None:
    trace, _ = crawl
    end = float(trace.t[-1])
    for moment in (0.0, 0.5 * end, end):
        low, high = violation_window(trace, moment)
        assert 0.0 <= low <= moment <= high <= end
        assert 0.09 * end <= high - low <= 0.1 * end + 1e-12


def test_pictures_without_the_display_tools_exits_4_naming_the_install(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setenv("PATH", str(tmp_path))  # no xvfb-run on it
    assert main(["pictures", str(tmp_path)]) == 4
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and "xvfb-run" in lines[0] and INSTALL in lines[0]


def test_pictures_of_a_missing_folder_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["pictures", str(tmp_path / "absent")]) == 2
    assert "is not a folder" in capsys.readouterr().err


@pytest.mark.skipif(bool(missing_tools()), reason="xvfb-run or a Vulkan driver is missing")
def test_pictures_renders_each_recording_beside_it(
    crawl: tuple[Trace, Verdict], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from PIL import Image

    trace, verdict = crawl
    folder = tmp_path / "check"
    write_recording(folder / "barrier-1.rrd", trace, verdict, {}, panel_for(trace, "barrier"))
    assert main(["pictures", str(tmp_path), "--timeout", "60"]) == 0
    picture = folder / "barrier-1.png"
    with Image.open(picture) as image:
        assert image.width == WIDTH and image.height > WIDTH / 2
        colours = image.convert("RGB").getcolors(maxcolors=1 << 16)
    assert colours is not None and len(colours) > 16  # not a blank screen
    assert picture.stat().st_size < 300_000
    assert not list(folder.glob(".*")), "temporary files left behind"
    assert main(["pictures", str(tmp_path)]) == 0
    assert "up to date" in capsys.readouterr().out
    assert shutil.which("xvfb-run")


def _committed(name: str) -> Path:
    """The first committed counterexample of ``name`` whose violation the re-checks confirmed."""
    for path in sorted(CELLS.glob(f"*/{name}-*.json")):
        if json.loads(path.read_text()).get("outcome") == "confirmed":
            return path
    raise AssertionError(f"no confirmed {name} counterexample under {CELLS}")


@pytest.mark.parametrize("name", ["barrier", "region", "proof_steps"])
def test_a_committed_counterexample_rebuilds_its_recording(
    name: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """Git holds the JSON, not the rendering: replay writes the missing recording, whose panel
    says what the JSON says, y up, the violation marked and the margin view filled."""
    from verification.cli import main
    from verification.panel import HEADLINES

    source = _committed(name)
    shutil.copy(source, tmp_path / source.name)
    shutil.copy(source.parent / "summary.json", tmp_path / "summary.json")
    path = tmp_path / source.name
    record = json.loads(path.read_text())
    recording = tmp_path / record["recording"]
    assert not recording.exists()
    assert main(["replay", str(path)]) == 1
    assert f"recording written: {recording}" in capsys.readouterr().out
    found = components(recording)
    timelines = {t for chunks in found.values() for c in chunks for t in c["timelines"]}
    assert timelines == {"sim_time", "step"}
    text = only(static(found, "/verdict"), "TextDocument:text")
    assert text.startswith(f"# {HEADLINES[record['outcome']]}")
    if record.get("kind"):
        assert f"**{record['kind']}**" in text
    assert only(static(found, "/world"), "Transform3D:scale") == [1.0, -1.0, 1.0]
    assert "/margin/violation" in found
    if record["property"] in catalog.TRACE_PROPERTIES:  # a state property has no run
        assert "/world/violation" in found
    assert [p for p in found if p.startswith("/margin/") and p != "/margin/violation"]


# -- recordings written by a second process (verification.recordings.write_aside) -------


def _nan_named(value: Any) -> Any:
    """``value`` with every NaN (a gap in a plot) as the string "nan", which equals itself."""
    if isinstance(value, float) and math.isnan(value):
        return "nan"
    if isinstance(value, list):
        return [_nan_named(v) for v in value]
    if isinstance(value, dict):
        return {k: _nan_named(v) for k, v in value.items()}
    return value


def started(found: dict[str, list[dict[str, Any]]]) -> dict[str, Any]:
    """``found`` without the recording's start time, the one field two writings differ in."""
    kept = dict(found)
    kept["/__properties"] = [
        {k: v for k, v in chunk.items() if k != "RecordingInfo:start_time"}
        for chunk in found["/__properties"]
    ]
    return _nan_named(kept)


def test_the_second_process_writes_what_this_one_writes(
    crawl: tuple[Trace, Verdict], tmp_path: Path
) -> None:
    trace, verdict = crawl
    bare = dataclasses.replace(verdict, series=None)  # completed before it is sent
    panel = panel_for(trace, "barrier")
    here = write_recording(tmp_path / "here.rrd", trace, verdict, {"law": "paper"}, panel)
    with recordings_aside():
        aside = write_aside(tmp_path / "aside.rrd", trace, bare, {"law": "paper"}, panel)
    assert aside == tmp_path / "aside.rrd"
    assert started(components(aside)) == started(components(here))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["aside.rrd", "here.rrd"]


def test_a_failure_in_the_second_process_is_raised_here(
    crawl: tuple[Trace, Verdict], tmp_path: Path
) -> None:
    trace, verdict = crawl
    taken = tmp_path / "taken.rrd"  # a folder: the file cannot be renamed onto it
    (taken / "inside").mkdir(parents=True)
    with recordings_aside(), pytest.raises(RuntimeError, match=r"taken\.rrd"):
        write_aside(taken, trace, verdict, {}, panel_for(trace, "barrier"))
    assert [p.name for p in tmp_path.iterdir()] == ["taken.rrd"]


def test_a_recording_is_written_here_once_the_second_process_is_gone(
    crawl: tuple[Trace, Verdict], tmp_path: Path
) -> None:
    from verification.recordings import _aside  # its writer process, to kill it

    trace, verdict = crawl
    with recordings_aside():
        ((process, _),) = _aside._WRITER
        process.kill()
        process.join()
        path = write_aside(tmp_path / "r.rrd", trace, verdict, {}, panel_for(trace, "barrier"))
        assert _aside._WRITER == []
    here = write_recording(tmp_path / "s.rrd", trace, verdict, {}, panel_for(trace, "barrier"))
    assert started(components(path)) == started(components(here))
