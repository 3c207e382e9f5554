"""STL requirements: the monitor against RTAMT, against the built-in barrier and constraint,
bad formulas refused before any run, and a violated requirement found, shrunk, confirmed and
recorded like a built-in property."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from controller import paper_dynamic, paper_static
from controller.designs import design_of
from verification import properties, simulate
from verification.cli import main
from verification.properties import stl
from verification.rechecks import scenario_from_json
from verification.simulation import Outcome

rtamt = pytest.importorskip("rtamt")  # the stl module itself refuses requirements without it


ROOT = Path(__file__).parents[2]


def _counterexamples() -> list[Path]:
    """Every committed counterexample of the barrier or the constraint: the corpus and the
    campaign's cells."""
    out = []
    for path in [*(ROOT / "tests" / "corpus").glob("*.json"), *(ROOT / "reports").rglob("*.json")]:
        try:
            record = json.loads(path.read_text())
        except ValueError:
            continue
        if isinstance(record, dict) and record.get("property") in ("barrier", "constraint"):
            out.append(path)
    return sorted(out)


#: The built-ins written in STL on the exact margins the built-ins read (``1 - |xi_i|`` and
#: ``kc_i - |x_i|``, exact to the last bit in the gap coordinates): the least margin over the
#: run is the robustness of 'always'.
BARRIER = stl.Requirement("stl-barrier", "always (gap1 > 0 and gap2 > 0)")
CONSTRAINT = stl.Requirement("stl-constraint", "always (room1 > 0 and room2 > 0)")
#: The same written as a reader of the paper would, on xi and x.
BARRIER_XI = stl.Requirement("stl-barrier-xi", "always (abs(xi1) < 1 and abs(xi2) < 1)")
CONSTRAINT_X = stl.Requirement("stl-constraint-x", "always (abs(x1) < kc1 and abs(x2) < kc2)")

FORMULAS = (
    "always (abs(x1) < kc1 + 1)",
    "eventually[0.5:1] (x1 > kc1)",
    "always[0:0.5] eventually[0.1:0.3] (x1 - 2 * z1 >= 0.1) or historically[0.2:0.6] (xi1 <= 0)",
    "once[0:1] (V1 > 2) -> not always[0.05:0.25] (abs(z2) < 1)",
    "historically (x2 < 2) and once[0.1:0.2] (x2 == 0.5)",
    "always ((tau1 > 1) iff (v2 < 0)) or eventually (sqrt(abs(g1)) * exp(xi2) >= pow(kc2, 2))",
)


def _rtamt(formula: str, signals: dict[str, np.ndarray], period: float | None) -> np.ndarray:
    spec = rtamt.StlDiscreteTimeOfflineSpecification()
    for name in stl.TRACE_SIGNALS:
        spec.declare_var(name, "float")
    if period is not None:
        spec.set_sampling_period(period, "s", 0.1)
    spec.spec = formula
    spec.parse()
    data = {"time": signals["t"].tolist(), **{k: v.tolist() for k, v in signals.items()}}
    return np.array([value for _, value in spec.evaluate(data)])


@pytest.mark.parametrize("formula", FORMULAS)
def test_the_monitor_is_rtamts_discrete_time_monitor_on_a_uniform_trace(formula: str) -> None:
    """The same min, max and subtractions of the same doubles: equal to the last bit, the
    infinite robustness of an empty window included."""
    rng = np.random.default_rng(3)
    n, period = 400, 0.05
    signals = {name: rng.normal(size=n) for name in stl.TRACE_SIGNALS}
    signals["t"] = np.arange(n) * period
    ours = stl.robustness(stl.Requirement("r", formula), signals)
    np.testing.assert_array_equal(ours, _rtamt(formula, signals, period))


def _uniform_signals(seed: int = 5, n: int = 801, period: float = 0.05) -> dict:
    rng = np.random.default_rng(seed)
    signals = {name: rng.normal(size=n) for name in stl.TRACE_SIGNALS}
    signals["t"] = np.arange(n) * period
    return signals


def _window(t: np.ndarray, at: int, begin: float, end: float) -> np.ndarray:
    """The steps of ``[t[at] + begin, t[at] + end]`` (a uniform grid: no empty window)."""
    slack = 1e-9
    return np.flatnonzero((t >= t[at] + begin - slack) & (t <= t[at] + end + slack))


def _least(values: np.ndarray, steps: np.ndarray) -> int:
    return int(steps[np.argmin(values[steps])])


def _largest(values: np.ndarray, steps: np.ndarray) -> int:
    return int(steps[np.argmax(values[steps])])


def _expected_witnesses(signals: dict) -> dict[str, int]:
    """Where each formula's robustness at t = 0 is decided, found by brute force over the
    steps of each window."""
    t, x1, x2, z1 = signals["t"], signals["x1"], signals["x2"], signals["z1"]
    inner = 0.02 - np.abs(z1)
    out = {"always[10:30] (abs(z1) < 0.02)": _least(inner, _window(t, 0, 10, 30))}
    out["eventually[2:4] (x1 > 0.5)"] = _largest(x1 - 0.5, _window(t, 0, 2, 4))
    left = _least(1 - x1, _window(t, 0, 1, 3))
    right = _largest(x2, _window(t, 0, 5, 6))
    out["always[1:3] (x1 < 1) and eventually[5:6] (x2 > 0)"] = (
        left if (1 - x1)[left] < x2[right] else right
    )
    out["always[1:3] (x1 < 1) or eventually[5:6] (x2 > 0)"] = (
        left if (1 - x1)[left] > x2[right] else right
    )
    out["not eventually[3:5] (x2 > 1)"] = _largest(x2 - 1, _window(t, 0, 3, 5))
    best = {j: _largest(x1, _window(t, j, 1, 2)) for j in _window(t, 0, 0, 10)}
    worst = min(best, key=lambda j: x1[best[j]])
    out["always[0:10] eventually[1:2] (x1 > 0)"] = best[worst]
    once = {j: _largest(x2, _window(t, j, -1, 0)) for j in _window(t, 0, 2, 4)}
    out["always[2:4] once[0:1] (x2 > 0)"] = once[min(once, key=lambda j: x2[once[j]])]
    hist = {j: _least(x1, _window(t, j, -0.5, 0)) for j in _window(t, 0, 6, 7)}
    out["eventually[6:7] historically[0:0.5] (x1 > 0)"] = hist[max(hist, key=lambda j: x1[hist[j]])]
    return out


def test_a_violation_is_reported_where_the_formulas_robustness_is_decided() -> None:
    """For each operator, windowed: the time the monitor reports is the step whose predicate
    gives the robustness at t = 0 (found by brute force over each window), inside the window,
    not where the inner predicate is least over the whole run."""
    signals = _uniform_signals()
    t = signals["t"]
    for formula, step in _expected_witnesses(signals).items():
        requirement = stl.Requirement("r", formula)
        assert stl.decided_at(requirement, signals) == t[step], formula
    whole = int(np.argmin(0.02 - np.abs(signals["z1"])))
    windowed = stl.decided_at(stl.Requirement("r", "always[10:30] (abs(z1) < 0.02)"), signals)
    assert not 10 <= t[whole] <= 30 or windowed == t[whole]
    assert 10 <= windowed <= 30


def test_a_safety_violation_is_first_seen_where_its_prefix_violates_it() -> None:
    """The bisection against a scan of every prefix, on random signals: the first time a
    prefix of the run violates a safety formula (``always (abs(x1) < 2.5)``: where ``|x1|``
    first reaches 2.5, before the decisive step where it is largest); ``None`` for a formula
    a prefix does not decide or one the run satisfies."""
    signals = _uniform_signals(n=301)
    t = signals["t"]
    for formula in (
        "always (abs(x1) < 2.5)",
        "always (abs(x1) < 2.5 and x2 < 2)",
        "historically (x2 < 2) and always[1:3] (abs(z1) < 1.5)",
        "not eventually (V1 > 2.2)",
    ):
        requirement = stl.Requirement("r", formula)
        scanned = next(
            float(t[end - 1])
            for end in range(1, len(t) + 1)
            if stl.robustness(requirement, {k: v[:end] for k, v in signals.items()})[0] < 0
        )
        assert stl.first_violated(requirement, signals) == scanned, formula
    first = stl.first_violated(stl.Requirement("r", "always (abs(x1) < 2.5)"), signals)
    assert first == t[int(np.argmax(np.abs(signals["x1"]) >= 2.5))]
    assert first < stl.decided_at(stl.Requirement("r", "always (abs(x1) < 2.5)"), signals)
    assert stl.first_violated(stl.Requirement("r", "eventually (x1 > 10)"), signals) is None
    assert stl.first_violated(stl.Requirement("r", "always (abs(x1) < 100)"), signals) is None


def test_a_windowed_requirements_verdict_is_timed_inside_its_window() -> None:
    """On the paper's static run: the margin of ``always[10:30] (...)`` is the tracking
    error's at the reported time, which lies inside the window (the errors are largest, over
    the whole run, before t = 10 s)."""
    trace = simulate(paper_static(horizon=30.0))
    given = stl.Requirement("settled", "always[10:30] (abs(z1) < 0.02 and abs(z2) < 0.02)")
    verdict = properties.requirement(trace, given)
    assert 10.0 <= verdict.time <= 30.0, verdict
    k = int(np.flatnonzero(np.asarray(trace.t) == verdict.time)[0])
    assert verdict.margin == 0.02 - float(np.max(np.abs(trace.z[k]))), verdict


def test_the_monitor_is_rtamts_on_the_steps_of_a_real_run() -> None:
    """Unbounded operators count no time: on the integrator's uneven steps the two agree too."""
    trace = simulate(paper_static(law="sign-corrected", horizon=5.0))
    signals = stl.signals_of(trace)
    for formula in (BARRIER.formula, CONSTRAINT.formula, "eventually (abs(z1) < 0.01)"):
        ours = stl.robustness(stl.Requirement("r", formula), signals)
        np.testing.assert_array_equal(ours, _rtamt(formula, signals, None))


def test_a_bounded_window_is_measured_in_seconds_on_uneven_steps() -> None:
    """``always[1:2]`` on steps at 0, 0.1, 1.5, 1.6, 3 s sees the steps at 1.5 and 1.6 s from
    t = 0; a window with no step inside it (``[0.5:0.6]``) takes the two steps around it."""
    t = np.array([0.0, 0.1, 1.5, 1.6, 3.0])
    x = np.array([5.0, 4.0, 3.0, 2.0, 1.0])
    signals = {name: np.zeros(5) for name in stl.TRACE_SIGNALS} | {"t": t, "x1": x}
    assert stl.robustness(stl.Requirement("r", "always[1:2] (x1 < 10)"), signals)[0] == 7.0
    assert stl.robustness(stl.Requirement("r", "always[0.5:0.6] (x1 < 10)"), signals)[0] == 6.0
    past = stl.robustness(stl.Requirement("r", "eventually[5:6] (x1 < 10)"), signals)
    assert np.all(past == -np.inf)  # past the end of the run: an empty window, as RTAMT's


def _built_in_series(trace, name: str) -> np.ndarray:
    """The built-in's margin at every step, without the negative margin it gives a stop at the
    barrier (the formula reads the last step as it is)."""
    series = np.array(properties.check_trace(trace, (name,))[name].series, float)
    if trace.status.outcome is Outcome.BARRIER_REACHED:
        series = series[:-1]
    return series


def _body(requirement: stl.Requirement, trace) -> np.ndarray:
    """The robustness of the formula's 'always' body at every step."""
    inner = requirement.formula.removeprefix("always ")
    return stl.robustness(stl.Requirement("body", inner), stl.signals_of(trace))


EPS = float(np.finfo(float).eps)


def _check_agreement(trace) -> None:
    """On the exact margins the two are the same numbers: equal to the last bit. On ``xi`` and
    ``x``, equal to the last bit where the run was in the joint coordinates (the kernel forms
    ``1 - |xi|`` and ``kc - |x|`` as the formula does) and within the rounding of ``xi`` and ``x``
    where it was in the gap coordinates: there ``z = c + h tanh(u)`` rounds by at most
    ``eps (|c| + 2 h + |z|)`` (the product, the sum and tanh's own), ``xi = z / k`` by that over
    ``k`` and ``eps`` more, and ``x = xd + z`` by ``eps |x|`` more, while the margins are exact."""
    in_gap = np.isfinite(trace.u[:, 0])
    c, h = 0.5 * np.abs(trace.kb - trace.ka), 0.5 * (trace.ka + trace.kb)
    z = np.abs(trace.z)
    k = np.where(trace.z > 0, trace.kb, trace.ka)
    for name, exact, written, rounding in (
        ("barrier", BARRIER, BARRIER_XI, EPS * ((c + 2 * h + z) / k + 1)),
        (
            "constraint",
            CONSTRAINT,
            CONSTRAINT_X,
            EPS * (c + 2 * h + z + np.abs(trace.x) + trace.kc),
        ),
    ):
        if name == "barrier" and not design_of(trace.scenario).has_barrier:
            continue  # the built-in barrier does not apply
        built = _built_in_series(trace, name)
        n = built.size
        assert np.array_equal(_body(exact, trace)[:n], built), name
        ours = stl.robustness(exact, stl.signals_of(trace))
        assert ours[0] == np.min(built) or trace.status.outcome is Outcome.BARRIER_REACHED
        paper = _body(written, trace)[:n]
        joint = ~in_gap[:n]
        assert np.array_equal(paper[joint], built[joint]), name
        bound = np.max(rounding[:n], axis=1)
        assert np.all(np.abs(paper - built)[~joint] <= bound[~joint]), name


@pytest.mark.parametrize("make", [paper_static, paper_dynamic])
@pytest.mark.parametrize("law", ["paper", "sign-corrected"])
def test_stl_barrier_and_constraint_give_the_built_ins_margins_on_the_paper_runs(
    make, law: str
) -> None:
    _check_agreement(simulate(make(law=law)))


@pytest.mark.parametrize("path", _counterexamples(), ids=lambda p: p.parent.name + "/" + p.stem)
def test_stl_barrier_and_constraint_give_the_built_ins_margins_on_the_committed_counterexamples(
    path: Path,
) -> None:
    _check_agreement(simulate(scenario_from_json(json.loads(path.read_text())["scenario"])))


def test_there_are_committed_counterexamples_to_cross_check() -> None:
    assert len(_counterexamples()) >= 10


@pytest.mark.parametrize(
    ("formula", "named"),
    [
        ("always (abs(x1) < ", "syntax error at column 18"),  # the end of the formula
        ("always (abs(y1) < kc1)", "at column 13: unknown signal 'y1'"),
        ("always[2:1] (x1 < kc1)", "a time bound must satisfy 0 <= a <= b"),
        ("always[40:50] (x1 < kc1)", "starts past the horizon (30 s)"),
        ("x1 < kc1 until[0:2] x1 > 0", "at column 10: 'until' is not evaluated"),
    ],
)
def test_a_bad_formula_exits_2_naming_its_place_before_any_run(
    formula: str, named: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "check"
    assert main(["check", "--require", f"r: {formula}", "--out", str(out)]) == 2
    assert named in capsys.readouterr().err
    assert not out.exists() or not any(out.iterdir())


def test_a_bad_requirements_file_exits_2_naming_the_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "r.toml"
    path.write_text(
        '[[requirement]]\nname = "ok"\nformula = "always (x1 < 1)"\n\n'
        '[[requirement]]\nname = "bad"\nformula = "always (w1 < 1)"\n'
    )
    assert main(["check", "--requirements", str(path), "--out", str(tmp_path / "c")]) == 2
    assert f"{path}:5: bad: at column 9: unknown signal 'w1'" in capsys.readouterr().err
    path.write_text('[[requirement]]\nname = "x"\nformula = "always (x1 < 1)"\nrate = 2\n')
    assert main(["check", "--requirements", str(path), "--out", str(tmp_path / "c")]) == 2
    assert "unknown field 'rate'" in capsys.readouterr().err


def test_a_name_of_a_built_in_property_is_refused() -> None:
    with pytest.raises(stl.RequirementError, match="the name of a built-in property"):
        stl.checked([stl.Requirement("barrier", "always (x1 < 1)")])


def test_a_prefix_decides_only_a_safety_formula() -> None:
    decided = {
        "always (x1 < 1)": True,
        "not eventually (x1 > 1)": True,
        "always (x1 < 1) and historically[0:1] (x2 > 0)": True,
        "eventually (x1 < 1)": False,
        "always eventually[0:1] (x1 < 1)": False,
        "(x1 > 0) iff (x2 > 0)": True,
        "always ((x1 > 0) iff (x2 > 0))": True,
    }
    for formula, expected in decided.items():
        tree = stl.parse(stl.Requirement("r", formula))
        assert stl.decided_on_prefix(tree) == expected, formula


def test_a_requirement_on_a_run_that_ended_early_is_inconclusive_unless_a_prefix_decides() -> None:
    """The printed law's finite-time blow-up ends the run early: a safety formula violated
    before the stop is violated; a formula about later times is not decided."""
    record = json.loads(
        (ROOT / "tests/corpus/paper-static-paper-barrier-lambda-3.json").read_text()
    )
    trace = simulate(scenario_from_json(record["scenario"]))
    assert not trace.status.completed
    small = stl.Requirement("small-z", "always (abs(z1) < 0.01)")
    settles = stl.Requirement("settles", "eventually (abs(z1) < 1e-9)")
    assert stl.checked([small, settles]) == ("small-z", "settles")
    assert properties.requirement(trace, small).status == "violated"
    assert properties.requirement(trace, settles).status == "inconclusive"


def test_a_violated_requirement_is_shrunk_confirmed_recorded_and_counted(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """The torque bound fails; the counterexample carries the formula, its robustness series
    is in the recording, the i.i.d. phase counts it, and replay reproduces it."""
    out = tmp_path / "check"
    given = "torque: always (abs(tau1) < 3 and abs(tau2) < 3)"
    code = main(
        ["check", "--law", "sign-corrected", "--require", given, "--examples", "10",
         "--iid", "20", "--out", str(out)]
    )  # fmt: skip
    assert code == 1
    summary = json.loads((out / "summary.json").read_text())
    entry = summary["properties"]["torque"]
    assert entry["status"] == "violated" and entry["iid"]["n"] == 20
    (found,) = out.glob("torque-*.json")
    record = json.loads(found.read_text())
    assert record["requirement"]["formula"] == "always (abs(tau1) < 3 and abs(tau2) < 3)"
    assert record["outcome"] == "confirmed" and record["kind"] == "negative robustness"
    assert record["margin"] < 0
    # Where the bound is first crossed, and (when later) where the robustness is decided,
    # both on the confirming re-check's run.
    happened = record["what_happened"]
    first = float(happened.split("first violated at t = ")[1].split(" s")[0])
    if "decided at t = " in happened:
        assert first < float(happened.split("decided at t = ")[1].split(" s")[0]), happened
    assert (out / record["recording"]).stat().st_size > 0
    # The table says why its min margin is not the counterexample's.
    assert "a counterexample is the\nminimal example shrinking reached" in capsys.readouterr().out
    assert main(["replay", str(found)]) == 1
    assert "negative robustness" in capsys.readouterr().out


def test_a_requirement_travels_with_its_check_and_changes_no_table(tmp_path: Path) -> None:
    """Requirements are arguments of the check, not state of the process: the summary names
    the requirement's claim, and afterwards the catalog knows only the built-in properties
    (another check, or a process that never saw the requirement, is not changed by it)."""
    from verification import catalog
    from verification.search import run_check

    before = dict(catalog.CLAIMS), dict(catalog.BY_NAME)
    torque = stl.Requirement("torque", "always (abs(tau1) < 3 and abs(tau2) < 3)")
    summary = run_check(
        paper_static(law="sign-corrected", horizon=2.0),
        scenario_name="paper-static",
        law="sign-corrected",
        examples=3,
        seed=0,
        out=tmp_path / "check",
        names=("torque",),
        shrink=False,
        requirements=(torque,),
    )
    entry = summary.properties["torque"]
    assert entry.claim == f"STL requirement {torque.formula}"
    assert entry.status == "violated"
    assert (dict(catalog.CLAIMS), dict(catalog.BY_NAME)) == before
    with pytest.raises(stl.RequirementError, match="neither a property nor a requirement"):
        run_check(
            paper_static(law="sign-corrected", horizon=2.0),
            scenario_name="paper-static",
            law="sign-corrected",
            examples=3,
            seed=0,
            out=tmp_path / "refused",
            names=("torque",),
        )
    assert not (tmp_path / "refused").exists()


def test_the_stl_barrier_never_holds_where_the_built_in_is_violated(tmp_path: Path) -> None:
    """Under the printed law the runs stop at the barrier (the built-in's finite-time
    blow-up), where the controller is undefined: a formula on the steps cannot see past the
    stop, so the STL barrier is undecided (exit 5), never ``holds``. The corrected law keeps it
    on the same search (exit 0)."""
    for law, expected in (("paper", 5), ("sign-corrected", 0)):
        name = f"stl-barrier-{law}"
        out = tmp_path / law
        given = f"{name}: {BARRIER.formula}"
        args = ["check", "--law", law, "--require", given, "--examples", "15", "--out", str(out)]
        assert main(args) == expected, law
        status = json.loads((out / "summary.json").read_text())["properties"][name]
        assert (status["status"] == "holds") == (law == "sign-corrected"), status["status"]


def test_a_requirements_file_adds_its_claims_to_the_registry(tmp_path: Path) -> None:
    path = tmp_path / "follow-up.toml"
    path.write_text(
        "[[requirement]]\n"
        'name = "torque-bound"\n'
        'formula = "always (abs(tau1) < 3 and abs(tau2) < 3)"\n'
        'claim = "the joint torques stay below 3 N m (a follow-up, eq. (7))"\n'
    )
    searches = tmp_path / "searches"
    check = ["check", "--law", "sign-corrected", "--requirements", str(path), "--examples", "5"]
    assert main([*check, "--out", str(searches / "a")]) == 1
    out = tmp_path / "claims.md"
    assert main(["claims", str(searches), "--out", str(out), "--requirements", str(path)]) == 0
    registry = json.loads(out.with_suffix(".json").read_text())
    (claim,) = [c for c in registry["claims"] if c["id"] == "torque-bound"]
    assert claim["columns"]["sign-corrected"]["status"] == "violated"
    assert f"{path}:1" in out.read_text()


def test_a_window_the_run_did_not_reach_is_not_judged() -> None:
    """A prefix of the run (completed up to ``until``) does not cover ``[2:3]``: neither a
    false requirement nor a true one is judged there, only what the prefix decides."""
    prefix = simulate(paper_static(horizon=5.0), until=1.0)
    assert prefix.status.completed and not prefix.covers_horizon
    for formula in ("always[2:3] (abs(z1) < 1e-12)", "always[2:3] (abs(z1) < 1)"):
        verdict = properties.requirement(prefix, stl.Requirement("late", formula))
        assert verdict.status == "inconclusive", (formula, verdict)
    early = stl.Requirement("early", "always[0:0.5] (abs(z1) < 1e-12)")
    assert properties.requirement(prefix, early).violated  # a safety formula the prefix decides
