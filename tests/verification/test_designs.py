"""Every design through the harness: kernel against controller/, paths, properties, search, CLI."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest
from helpers import assert_kernel_signals_are_controllers, run_python
from hypothesis import given, settings
from numpy.testing import assert_allclose

from controller import (
    EllipseConstraint,
    Gains,
    Lissajous,
    Robot,
    Scenario,
    ScenarioError,
    designs,
    vector_field,
)
from controller.designs import DESIGNS
from verification import properties, simulate
from verification.cli import main
from verification.fastpath import CACHE_VARIABLE, GAP, OK, SIGNALS, fast_path
from verification.properties import kernel_alpha
from verification.scenarios import SampledStates, sampled_states, scenarios
from verification.search import run_check
from verification.simulation import position_deviation

#: Every design: the built-in three and the installed plug-ins (in CI, the example of
#: examples/rational-barrier, which the tests session installs).
NAMES = list(designs.designs())
EXAMPLE_PLUGIN = "rational-blf"


def test_the_example_plugin_is_checked_where_ci_runs() -> None:
    """CI installs examples/rational-barrier: there every test of this module runs on it too."""
    if os.environ.get("CI") or EXAMPLE_PLUGIN in NAMES:
        assert EXAMPLE_PLUGIN in NAMES, designs.refused_designs()
        assert DESIGNS.get(EXAMPLE_PLUGIN) is None
    else:
        pytest.skip("examples/rational-barrier is not installed")


def started(design: str, offset: tuple[float, float] = (-0.004, 0.003), **changes: object):
    """A scenario of ``design`` at rest at ``xd(0) + offset`` (inside K = 0.01 m)."""
    from controller import Circle

    reference = changes.get("reference", Circle())
    xd0 = reference.sample(np.array([0.0])).xd[0]  # type: ignore[attr-defined]
    x0 = (float(xd0[0] + offset[0]), float(xd0[1] + offset[1]))
    return Scenario(
        design=design,
        law=changes.pop("law", "sign-corrected"),  # type: ignore[arg-type]
        initial_position=x0,
        **changes,  # type: ignore[arg-type]
    )


SCENARIOS = {
    f"{name}-{kind}": started(name, **changes)
    for name in NAMES
    for kind, changes in {
        "static": {},
        "ellipse": {"constraint": EllipseConstraint(), "law": "paper"},
        "other": {
            "robot": Robot(m1=0.7, m2=2.2, l1=0.35, l2=0.28, base=(0.05, -0.33)),
            "theta_hat0": (1.0, -0.4),
            "initial_velocity": (0.02, -0.01),
            "elbow": -1,
            "reference": Lissajous(amplitude=(0.09, 0.07), rate=(0.7, 1.3), phase=(0.2, 1.0)),
            "gains": Gains(lam=0.5, Gamma=(2.0, 0.5), Kv=(3.0, 1.5), Kz=(2.0, 6.0)),
        },
    }.items()
}


def states_inside(scenario: Scenario, rng: np.random.Generator, count: int) -> list:
    """Random ``(t, state)`` pairs strictly inside the design's limits."""
    design = designs.design_of(scenario)
    out = []
    for t in rng.uniform(0, scenario.horizon, count):
        reference, constraint = scenario.signals_at(np.array(t))
        limits = design.limits(scenario, constraint, reference)
        fraction = rng.uniform(-0.98, 0.98, 2)
        above = np.minimum(limits.k_b, constraint.kc - reference.xd)  # within the region
        below = np.minimum(limits.k_a, constraint.kc + reference.xd)
        x = reference.xd + np.where(fraction > 0, fraction * above, fraction * below)
        q = scenario.robot.inverse_kinematics(x, scenario.elbow)
        out.append((t, np.concatenate((q, rng.normal(0, 1.0, 2), rng.normal(0, 2.0, 2)))))
    return out


@pytest.mark.parametrize("key", list(SCENARIOS))
def test_kernel_rhs_equals_controller_vector_field_for_every_design(
    key: str, rng: np.random.Generator
) -> None:
    """As tests/verification/test_kernel.py does for the paper's design: 1e-9 relative."""
    scenario = SCENARIOS[key]
    path = fast_path(scenario)
    dy = np.empty(6)
    for t, state in states_inside(scenario, rng, 60):
        assert path.rhs(t, state, dy) == OK
        expected = vector_field(scenario, t, state)
        assert_allclose(dy, expected, rtol=1e-9, atol=1e-9 * np.abs(expected).max())


@pytest.mark.parametrize("key", list(SCENARIOS))
def test_kernel_signals_equal_controller_signals_for_every_design(key: str) -> None:
    assert_kernel_signals_are_controllers(simulate(SCENARIOS[key].replace(horizon=3.0)))


@pytest.mark.slow
@pytest.mark.parametrize("name", NAMES)
def test_fast_and_reference_paths_agree_for_every_design(name: str) -> None:
    """Both paths within 1e-7 m over 8 s at rtol = 1e-10 of DOP853 at rtol = 1e-13 on the
    compiled right-hand side, the bound the paper's design is held to. Through the tight run,
    as in ``test_simulation.py``: the reference's steps at rtol = 1e-10 can be too long to
    interpolate one trace at the other's steps to 1e-7 m."""
    scenario = SCENARIOS[f"{name}-static"].replace(horizon=8.0)
    fast = simulate(scenario, rtol=1e-10, atol=1e-12)
    reference = simulate(scenario, method="DOP853", rtol=1e-10, atol=1e-12)
    tight = simulate(scenario, method="DOP853", rtol=1e-13, atol=1e-15, compiled_rhs=True)
    assert fast.status.completed and reference.status.completed and tight.status.completed
    assert position_deviation(fast, tight) < 1e-7
    assert position_deviation(reference, tight) < 1e-7


class OwnLimits(designs.Quadratic):
    name = "own-limits"

    def limits(self, scenario, constraint, reference):  # type: ignore[no-untyped-def]
        return super().limits(scenario, constraint, reference)


class OwnCoupling(designs.Quadratic):
    name = "own-coupling"

    def coupling(self, z, limits):  # type: ignore[no-untyped-def]
        return 2.0 * super().coupling(z, limits)


class BoundShape(designs.Quadratic):
    name = "bound-shape"

    def shape(self, xi):  # type: ignore[no-untyped-def]
        return 0.5 * xi**2


@pytest.mark.parametrize(
    ("design", "named"),
    [
        (OwnLimits(), "its limits are its own"),
        (OwnCoupling(), "it defines coupling anew"),
        (BoundShape(), "BoundShape.shape must be a @staticmethod"),
    ],
)
def test_the_kernel_refuses_a_design_it_cannot_follow(
    design: designs.Design, named: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A user's input, not a fault of the harness: refused as a scenario is (exit 2), naming
    what the fast path cannot compute."""
    monkeypatch.setitem(DESIGNS, design.name, design)
    scenario = Scenario(design=design.name)
    with pytest.raises(ScenarioError, match=f"has no compiled fast path|{named}") as raised:
        fast_path(scenario)
    assert named in str(raised.value)


@pytest.mark.parametrize("name", NAMES)
def test_every_claim_of_each_design_holds_under_the_corrected_law(name: str) -> None:
    """Barrier (where it applies), constraint, bounded, lyapunov and the proof steps, for each
    design's own V1, slope and dissipation."""
    scenario = SCENARIOS[f"{name}-static"]
    found = properties.check_trace(simulate(scenario))
    rng = np.random.default_rng(3)
    pairs = states_inside(scenario, rng, 16)
    states = SampledStates(np.array([t for t, _ in pairs]), np.array([y for _, y in pairs]))
    found.update(properties.check_states(scenario, states))
    for prop, verdict in found.items():
        if prop == "convergence":
            continue
        expected = "not applicable" if prop in designs.designs()[name].not_applicable else "holds"
        assert verdict.status == expected, (prop, verdict)


def test_the_printed_law_breaks_32_on_every_design() -> None:
    """(32) reads each design's energy: the printed law breaks it on all three."""
    for name in NAMES:
        scenario = SCENARIOS[f"{name}-static"].replace(law="paper")
        pairs = states_inside(scenario, np.random.default_rng(5), 16)
        states = SampledStates(np.array([t for t, _ in pairs]), np.array([y for _, y in pairs]))
        margins = properties.proof_margins(scenario, states)
        assert margins["(32)"].min() < 0, name
        for step in ("(19)", "(21)", "(22)", "(27)"):
            assert margins[step].min() >= 0, (name, step, margins[step].min())


def test_barrier_is_not_applicable_on_quadratic_never_holds() -> None:
    trace = simulate(started("quadratic"))
    verdict = properties.barrier(trace)
    assert verdict.status == "not applicable" and "quadratic" in verdict.detail
    assert not verdict.violated
    assert properties.check_trace(trace, ("barrier",))["barrier"].status == "not applicable"


def test_a_search_of_an_inapplicable_property_says_not_applicable(tmp_path: Path) -> None:
    summary = run_check(
        started("quadratic"),
        scenario_name="paper-static",
        law="sign-corrected",
        examples=3,
        seed=0,
        out=tmp_path,
        names=("barrier",),
    )
    assert summary.properties["barrier"].status == "not applicable"
    assert not summary.violated


def test_a_stop_at_the_constant_barrier_is_not_reaching_the_constraint() -> None:
    """Under the printed law with a small ``Kv``, the constant barrier is reached at t = 2.2 s
    while ``x`` is still 5 mm inside ``kc``: the barrier is violated, the constraint is not."""
    scenario = started("constant-barrier", offset=(-0.005, 0.005), law="paper")
    scenario = scenario.replace(gains=Gains(Kv=(1e-3, 1e-3)))
    trace = simulate(scenario)
    assert trace.status.outcome.value == "barrier reached"
    found = properties.check_trace(trace, ("barrier", "constraint"))
    assert found["barrier"].violated
    assert found["constraint"].status == "inconclusive"
    assert found["constraint"].margin > 1e-3 and "design's barrier" in found["constraint"].detail
    # The paper's design on the same start: a stop at its barrier is the constraint.
    tv = simulate(scenario.replace(design="tv-asymmetric-blf"))
    if tv.status.outcome.value == "barrier reached":
        assert properties.constraint(tv).violated


def test_the_quadratic_design_leaves_the_box_from_the_papers_own_start() -> None:
    trace = simulate(Scenario(design="quadratic", law="sign-corrected"))
    assert trace.status.completed
    verdict = properties.constraint(trace)
    assert verdict.violated and verdict.margin < -0.05


@pytest.mark.parametrize("name", NAMES)
def test_strategies_draw_starts_the_design_admits(name: str) -> None:
    """Every drawn scenario is built (so its start passed the design's condition) and keeps the
    base's design; the states lie inside the design's limits."""
    base = SCENARIOS[f"{name}-static"]

    @settings(max_examples=15, database=None)
    @given(
        scenarios(base).flatmap(lambda s: sampled_states(s, kernel_alpha).map(lambda st: (s, st)))
    )
    def draw(pair: tuple[Scenario, SampledStates]) -> None:
        scenario, states = pair
        assert scenario.design == name
        centre, half = designs.design_of(scenario).start_box(scenario)
        assert np.all(np.abs(np.asarray(scenario.initial_position) - centre) < half)
        signals = properties.state_signals(scenario, states)
        assert np.all(np.abs(np.column_stack((signals["xi1"], signals["xi2"]))) < 1.0)

    draw()


def test_the_default_design_draws_the_papers_start_first() -> None:
    from hypothesis import find

    found = find(scenarios(Scenario()), lambda s: True)
    assert found.initial_position == (0.0, 0.0) and found.design == designs.DEFAULT


def test_cli_lists_the_designs(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["designs"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert [line.split("\t")[0].split()[0] for line in lines] == NAMES
    assert "(default)" in lines[0]


def test_cli_refuses_a_start_the_design_cannot_take(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    status = main(["check", "--design", "constant-barrier", "--out", str(tmp_path)])
    err = capsys.readouterr().err.strip().splitlines()
    assert status == 2 and len(err) == 1
    assert "constant-barrier condition |z_i(0)| < K_i" in err[0] and "0.14 m" in err[0]
    assert not list(tmp_path.iterdir())


@pytest.mark.parametrize(
    "argv", [["--initial-position", "0.1"], ["--initial-position", "a,b"], ["--design", "lqr"]]
)
def test_cli_refuses_bad_design_options(argv: list[str], tmp_path: Path) -> None:
    assert main(["check", *argv, "--out", str(tmp_path)]) == 2


def test_cli_checks_the_constant_barrier_from_the_reference(tmp_path: Path) -> None:
    argv = ["check", "--design", "constant-barrier", "--initial-position", "0.14,0"]
    argv += ["--law", "sign-corrected", "--properties", "constraint", "--examples", "3"]
    assert main([*argv, "--horizon", "5", "--out", str(tmp_path)]) == 0


def test_replay_takes_another_design(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A constraint counterexample of the quadratic design, replayed under the paper's design,
    holds there: the barrier is what kept the box."""
    import json

    from verification.rechecks import scenario_to_json

    scenario = Scenario(design="quadratic", law="sign-corrected", horizon=10.0)
    path = tmp_path / "record.json"
    path.write_text(json.dumps({"property": "constraint", "scenario": scenario_to_json(scenario)}))
    assert main(["replay", str(path)]) == 1
    assert "violated" in capsys.readouterr().out
    assert main(["replay", str(path), "--design", "tv-asymmetric-blf"]) == 0
    assert "constraint: holds" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("law", "broken"),
    [
        ("sign-corrected", False),
        ("paper", False),
        ("mutant-coupling-sign", True),
        ("mutant-coupling-dropped", True),
        ("mutant-kv-sign", False),
    ],
)
def test_31_reads_the_coupling_the_kernel_feeds_back(law: str, broken: bool) -> None:
    """(31), ``g = -dV1/dz``, fails exactly for a controller whose ``g`` is not its ``V1``'s."""

    scenario = Scenario(law=law)
    pairs = states_inside(scenario, np.random.default_rng(7), 16)
    states = SampledStates(np.array([t for t, _ in pairs]), np.array([y for _, y in pairs]))
    assert (properties.proof_margins(scenario, states)["(31)"].min() < 0) == broken


@pytest.mark.parametrize("name", NAMES)
def test_31_holds_for_every_design_where_the_proof_is_tight(name: str) -> None:
    """Near z = 0, near the barrier and in between (the strategies' bands), at 64 states."""
    base = SCENARIOS[f"{name}-static"]

    @settings(max_examples=8, database=None)
    @given(sampled_states(base, kernel_alpha, 8))
    def check(states: SampledStates) -> None:
        assert properties.proof_margins(base, states)["(31)"].min() >= 0

    check()


def test_a_diverged_quadratic_run_is_not_a_barrier_stop() -> None:
    """Without a barrier, ``|xi| >= 1`` at the last step says nothing about why a run ended:
    from ``x1(0) = -0.14`` m, ``xi_1(0) = -0.28 / 0.15``, stopped by ``max_state`` at once."""
    scenario = Scenario(design="quadratic", law="sign-corrected", initial_position=(-0.14, 0.0))
    trace = simulate(scenario, max_state=1e-3)
    assert float(np.max(np.abs(trace.xi[-1]))) > 1.0
    assert trace.status.outcome.value == "diverged", trace.status


def test_reproduce_runs_another_design_and_names_it(tmp_path: Path) -> None:
    # The runs and their table; the feasible-set maps are tests/verification/test_feasible.py's.
    argv = ["reproduce", "--design", "quadratic", "--law", "sign-corrected", "--feasible-grid", "0"]
    assert main([*argv, "--scenario", "paper-static", "--out", str(tmp_path)]) == 0
    summary = (tmp_path / "README.md").read_text()
    assert "| paper-static | sign-corrected, quadratic |" in summary
    assert "| -87." in summary  # min (kc - |x|) in mm: the quadratic design leaves the box


BARRIER_NAMES = [name for name in NAMES if designs.designs()[name].has_barrier]


@pytest.mark.parametrize("name", BARRIER_NAMES)
def test_the_gap_field_is_the_joint_field_for_every_design_with_a_barrier(
    name: str, rng: np.random.Generator
) -> None:
    """As tests/verification/test_kernel.py holds the paper's design: against the rescaled time,
    d(qdot, theta_hat)/ds = sigma times the joint field, on each design's own kernel (for a
    plug-in, its generated module with the exact-gap forms of its shape)."""
    scenario = SCENARIOS[f"{name}-static"]
    path = fast_path(scenario)
    joint, rescaled, gap = np.empty(6), np.empty(7), np.empty(7)
    for t, state in states_inside(scenario, rng, 30):
        path.to_gap(t, np.ascontiguousarray(state), gap)
        assert path.rescaled(gap, rescaled) == OK
        assert path.rhs(t, state, joint) == OK
        sigma = np.prod(1.0 / np.cosh(gap[1:3]) ** 2)
        assert_allclose(rescaled[3:] / sigma, joint[2:], rtol=1e-9, atol=1e-12)
        rows = path.signals_along(np.array([t]), gap[None, 1:], GAP)[0]
        joint_rows = path.signals_along(np.array([t]), state[None, :])[0]
        for signal in ("V1", "V2", "g1", "g2"):
            column = SIGNALS.index(signal)
            assert rows[column] == pytest.approx(joint_rows[column], rel=1e-9), signal


def test_a_second_process_loads_a_plugin_fast_path_from_the_cache() -> None:
    """The generated module is compiled once: a fresh process finds numba's cache of it."""

    if EXAMPLE_PLUGIN not in NAMES:
        pytest.skip("examples/rational-barrier is not installed")
    simulate(Scenario(design=EXAMPLE_PLUGIN, horizon=0.5))  # compiled here, if it was not
    probe = (
        "from controller import Scenario\n"
        "from verification import simulate\n"
        "from verification.fastpath import fast_path\n"
        f"scenario = Scenario(design={EXAMPLE_PLUGIN!r}, horizon=0.5)\n"
        "simulate(scenario)\n"
        "stats = fast_path(scenario).kernel.integrate.stats\n"
        "print(stats.cache_hits and sum(stats.cache_hits.values()), "
        "sum(stats.cache_misses.values()))\n"
    )
    found = run_python(probe, timeout=600)
    hits, misses = (int(n) for n in found.stdout.split())
    assert (hits, misses) == (1, 0), found.stdout
    assert "compiling the fast path" not in found.stderr, found.stderr


def test_a_new_plugin_fast_path_says_that_it_compiles_once(tmp_path: Path) -> None:
    """A plug-in design's first run compiles its fast path (tens of seconds): the process says
    so, with how long and where it is kept; a second process with the same cache is silent."""
    if EXAMPLE_PLUGIN not in NAMES:
        pytest.skip("examples/rational-barrier is not installed")
    probe = (
        "from controller import Scenario\n"
        "from verification.fastpath import fast_path\n"
        f"fast_path(Scenario(design={EXAMPLE_PLUGIN!r}, horizon=0.5))\n"
    )
    first = run_python(probe, env={CACHE_VARIABLE: str(tmp_path)})
    assert f"compiling the fast path of design {EXAMPLE_PLUGIN!r}" in first.stderr, first.stderr
    assert str(tmp_path) in first.stderr
    again = run_python(probe, env={CACHE_VARIABLE: str(tmp_path)})
    assert "compiling" not in again.stderr, again.stderr


def test_an_unwritable_cache_is_refused_naming_the_variable(tmp_path: Path) -> None:
    """A plug-in's fast path goes to $BLF_HARNESS_CACHE: where that cannot be written, the
    check is refused (exit 2) naming the variable, not a traceback. A fresh process: this one
    may hold the plug-in's fast path already, and would not write it again."""
    if EXAMPLE_PLUGIN not in NAMES:
        pytest.skip("examples/rational-barrier is not installed")
    blocked = tmp_path / "a-file"
    blocked.write_text("not a folder")
    probe = (
        "from controller import Scenario, ScenarioError\n"
        "from verification.fastpath import fast_path\n"
        "try:\n"
        f"    fast_path(Scenario(design={EXAMPLE_PLUGIN!r}))\n"
        "except ScenarioError as refused:\n"
        "    print(refused)\n"
    )
    found = run_python(probe, env={CACHE_VARIABLE: str(blocked)})
    assert "set BLF_HARNESS_CACHE to a writable folder" in found.stdout, found.stdout
