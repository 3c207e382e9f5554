"""The feasible-set estimator: a known area within its stated bound, and the written report."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from controller import paper_dynamic, paper_static
from verification import simulate
from verification.cli import main
from verification.outputs import write_feasible
from verification.search import AreaEstimate, Feasible, feasible, row_area, torque_series_to_json

DISKS = [(0.0, 0.0, 0.1), (0.03, -0.02, 0.07), (0.0, 0.0, 0.1499), (0.1, 0.1, 0.04)]


@pytest.mark.parametrize(("cx", "cy", "r"), DISKS)
def test_row_area_recovers_a_disk_within_its_bound(cx: float, cy: float, r: float) -> None:
    """A disk meets both assumptions of the bound (convex), so the error must lie within it.

    The bound is what it says it is: a disk's row length ``L(y)`` varies by ``4 r`` in total,
    so the bound is ``4 r dy`` plus the bisections' brackets, under ``5 r dy``.
    """
    estimate = row_area(
        lambda x, y: (x - cx) ** 2 + (y - cy) ** 2 < r * r,
        np.array([0.0, 0.0]),
        np.array([0.15, 0.15]),
    )
    exact = math.pi * r * r
    assert abs(estimate.area - exact) <= estimate.uncertainty
    assert estimate.uncertainty < 5 * r * (0.3 / 41)
    assert estimate.boundary.shape[1] == 2 and len(estimate.boundary) >= 4


def test_the_bound_is_not_a_formality() -> None:
    """With one bisection and a coarse grid the error grows, and the bound with it."""
    fine = row_area(lambda x, y: x * x + y * y < 0.01, np.zeros(2), np.full(2, 0.15))
    coarse = row_area(lambda x, y: x * x + y * y < 0.01, np.zeros(2), np.full(2, 0.15), 5, 1)
    assert coarse.uncertainty > 3 * fine.uncertainty
    assert abs(coarse.area - math.pi * 0.01) <= coarse.uncertainty


def test_a_full_box_has_its_area() -> None:
    estimate = row_area(lambda x, y: True, np.array([0.1, 0.0]), np.array([0.15, 0.1]))
    assert abs(estimate.area - 0.06) <= estimate.uncertainty < 1e-6


@pytest.mark.parametrize("kwargs", [{"grid": 1}, {"bisections": 0}, {"half": np.array([0.1, 0.0])}])
def test_row_area_refuses_what_it_cannot_estimate(kwargs: dict) -> None:
    arguments = {"centre": np.zeros(2), "half": np.full(2, 0.1), **kwargs}
    with pytest.raises(ValueError, match="need grid >= 2"):
        row_area(lambda x, y: True, **arguments)


def test_guaranteed_sets_are_the_designs_boxes() -> None:
    """Paper-static: (33) gives 0.3 x 0.3 m, the constant barrier 2 K = 0.02 m per side
    around xd(0) = (0.14, 0), the quadratic design's theorem no constraint at all."""
    scenario = paper_static()
    areas = {d: feasible(scenario, d, grid=2, bisections=1) for d in DESIGN_NAMES}
    assert areas["tv-asymmetric-blf"].guaranteed_area == pytest.approx(0.09, rel=1e-12)
    assert areas["constant-barrier"].guaranteed_area == pytest.approx(4e-4, rel=1e-9)
    box = areas["constant-barrier"].guaranteed_box
    assert box is not None
    assert np.allclose(box, ((0.14, 0.0), (0.01, 0.01)), rtol=0, atol=1e-15)
    assert areas["quadratic"].guaranteed_area == 0.0
    assert areas["quadratic"].guaranteed_box is None


DESIGN_NAMES = ("tv-asymmetric-blf", "constant-barrier", "quadratic")


def test_write_feasible_writes_the_table_and_a_map(tmp_path: Path) -> None:
    files = write_feasible({"paper-static": paper_static(horizon=1.0)}, tmp_path, 3, 2)
    assert [f.name for f in files] == ["feasible-set.json", "feasible-paper-static.png"]
    document = json.loads(files[0].read_text())
    entry = document["scenarios"]["paper-static"]
    assert set(entry) == set(DESIGN_NAMES)
    baseline = entry["constant-barrier"]
    assert baseline["guaranteed_ratio_to_constant_barrier"] == 1.0
    tv = entry["tv-asymmetric-blf"]
    ratio = tv["guaranteed_area"] / baseline["guaranteed_area"]
    assert tv["guaranteed_ratio_to_constant_barrier"] == pytest.approx(ratio, rel=1e-15)
    # Over 1 s, K = (0.15 - 0.14 cos(0), 0.15 - 0.14 sin(0.5)): the box is 0.3 m wide.
    k = (0.01, 0.15 - 0.14 * math.sin(0.5))
    assert ratio == pytest.approx(0.09 / (4 * k[0] * k[1]), rel=1e-9)
    assert tv["observed_area"] > 0 and tv["observed_uncertainty"] >= 0
    assert files[1].stat().st_size > 1000
    assert not list(tmp_path.glob(".*")), "temporary files left behind"


@pytest.mark.slow
@pytest.mark.parametrize("make", [paper_static, paper_dynamic])
@pytest.mark.parametrize("design", DESIGN_NAMES)
def test_the_maps_membership_is_the_traces(make, design: str) -> None:
    """kept() compares x and kc in the kernel; kept_by_trace() reads the whole trace: the
    same answer at starts across each design's box, its edges and, for the quadratic design,
    beyond the region, under both laws."""
    from controller.designs import designs as offered
    from verification.search import kept, kept_by_trace

    for law in ("sign-corrected", "paper"):
        base = make(law=law, horizon=4.0, initial_velocity=(0.0, 0.0))
        base = base.replace(design=design, initial_position=_start(base))
        centre, half = offered()[design].start_box(base)
        answers = []
        for fx in (-0.999, -0.5, 0.0, 0.7, 0.9999):
            for fy in (-0.9999, 0.3, 0.999):
                start = (float(centre[0] + fx * half[0]), float(centre[1] + fy * half[1]))
                scenario = base.replace(initial_position=start)
                answers.append(kept(scenario))
                assert answers[-1] == kept_by_trace(scenario), (law, start)
        # Both answers occur: under the corrected law the paper's design keeps every start of
        # its box; the quadratic design, without a barrier, leaves the region from these.
        if design == "tv-asymmetric-blf" and law == "sign-corrected":
            assert all(answers)
        if design == "quadratic":
            assert not all(answers)


def test_a_start_that_leaves_is_simulated_until_it_leaves() -> None:
    """The map's run (``fast_run(region=True)``) ends at the first accepted step outside
    ``|x_i| < kc_i``, having taken the full run's steps until then; a start that stays takes
    the full run, step for step. Outside is judged on the trace's own ``x`` and ``kc``."""
    from verification.fastpath import COMPLETED, LEFT_REGION
    from verification.simulation import fast_run

    base = paper_dynamic(law="sign-corrected", initial_velocity=(0.0, 0.0))
    base = base.replace(design="quadratic", initial_position=_start(base))
    leaving = base.replace(initial_position=(0.0, 0.1))
    code, t, y, *_ = fast_run(leaving, region=True)
    full = simulate(leaving)
    outside = np.flatnonzero(np.any(np.abs(full.x) >= full.kc, axis=1))
    assert code == LEFT_REGION and outside.size
    assert len(t) == outside[0] + 1 < len(full.t) / 10
    np.testing.assert_array_equal(t, full.t[: len(t)])
    np.testing.assert_array_equal(y[:, :2], full.q[: len(t)])
    staying = base.replace(design="tv-asymmetric-blf")
    code, t, y, *_ = fast_run(staying, region=True)
    whole = fast_run(staying)
    assert code == COMPLETED
    np.testing.assert_array_equal(t, whole[1])
    np.testing.assert_array_equal(y, whole[2])


def _start(scenario):
    """xd(0): inside every design's start box."""
    xd = scenario.reference.sample(np.array([0.0])).xd[0]
    return (float(xd[0]), float(xd[1]))


def test_two_worker_processes_give_the_single_process_maps(tmp_path: Path) -> None:
    """One pool serves every map; its rows are the same simulations, so the same bytes."""
    scenarios = {"paper-static": paper_static(horizon=1.0)}
    one = write_feasible(scenarios, tmp_path / "one", 3, 2)[0].read_bytes()
    two = write_feasible(scenarios, tmp_path / "two", 3, 2, workers=2)[0].read_bytes()
    assert one == two


def test_cli_feasible_refuses_a_grid_of_one(tmp_path: Path) -> None:
    assert main(["feasible", "--grid", "1", "--out", str(tmp_path)]) == 2
    assert not list(tmp_path.iterdir())


def test_cli_feasible_writes_its_files(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    argv = ["feasible", "--grid", "2", "--bisections", "1", "--scenario", "paper-static"]
    assert main([*argv, "--out", str(tmp_path)]) == 0
    assert (tmp_path / "feasible-set.json").is_file()
    assert (tmp_path / "feasible-paper-static.png").is_file()
    assert "feasible-set.json" in capsys.readouterr().out


def test_the_constant_barrier_rings_at_one_over_k_per_root_mass() -> None:
    """Why a constant-barrier start costs the map 3-4 paper-design starts: its closed loop has
    lightly damped modes at ``sqrt(mu_i) / K`` rad/s (100 and ~62 for ``K = 1 cm``), where
    ``mu_i`` are the eigenvalues of ``Mx^-1``.

    Near ``z = 0`` the coupling is ``g = -xi / (K (1 - xi^2)) ~ -z / K^2``, a spring of
    stiffness ``1 / K^2``, and ``v = zdot + s z`` (the linear part of (20)), so the error obeys
    ``Mx zddot + (Mx s + Kv) zdot + (Kv s + 1 / K^2) z = 0`` to first order:
    ``omega_i^2 = mu_i (1 / K^2 + Kv s)``. The frequency of a mode ``lambda`` is
    ``omega sqrt(1 - zeta^2)`` with ``zeta = -Re(lambda) / |lambda|``. The Jacobian's
    oscillatory frequencies (central differences of the kernel's field) must then equal
    ``sqrt(mu_i) / K`` within ``K^2 Kv s / 2 + (Re / Im)^2 + 3 max(xi^2)`` (the spring's
    stiffening, ``g'(z) = (1 + xi^2) / (K^2 (1 - xi^2)^2)``, ~ ``1 + 3 xi^2``).
    """
    from verification.simulation import compiled_field

    scenario = paper_static(
        law="sign-corrected", design="constant-barrier", initial_position=(0.149, 0.0)
    )
    trace = simulate(scenario)
    k = int(np.searchsorted(trace.t, 25.0))
    y = np.concatenate((trace.q[k], trace.qdot[k], trace.theta_hat[k]))
    field = compiled_field(scenario)
    jacobian = np.empty((6, 6))
    for j in range(6):
        step = np.zeros(6)
        step[j] = 1e-7 * max(1.0, abs(y[j]))
        jacobian[:, j] = (field(trace.t[k], y + step) - field(trace.t[k], y - step)) / (2 * step[j])
    modes = np.linalg.eigvals(jacobian)
    oscillating = sorted((m for m in modes if m.imag > 0), key=lambda m: -m.imag)[:2]
    K = float(trace.ka[k, 0])
    assert np.allclose(trace.ka[k], K) and np.allclose(trace.kb[k], K)
    mu = np.sort(np.linalg.eigvalsh(np.linalg.inv(scenario.robot.task_inertia(trace.q[k]))))
    predicted = np.sqrt(mu[::-1]) / K
    s = math.sqrt(scenario.gains.lam)  # constant limits: s^2 = lam, eq. (20)
    stiffening = 3.0 * float(np.max(trace.xi[k] ** 2))
    for mode, expected in zip(oscillating, predicted, strict=True):
        bound = K**2 * max(scenario.gains.Kv) * s / 2 + (mode.real / mode.imag) ** 2 + stiffening
        assert abs(mode.imag / expected - 1.0) <= bound, (mode, expected, bound)


@pytest.mark.parametrize("design", ["tv-asymmetric-blf", "quadratic"])
def test_a_maps_start_is_kept_as_the_scenario_started_there_is(design: str) -> None:
    """The map's member (kernel and packed arrays found once, the joint state at rest from the
    inverse kinematics) answers as :func:`kept` of the scenario built and validated at that
    start, before and after a trip through pickle, on both sides of the boundary; a base that
    is not at rest is refused."""
    import pickle

    from controller.designs import designs as offered
    from verification.search import kept
    from verification.search._feasible import _Kept

    base = paper_static(law="sign-corrected", horizon=3.0, initial_velocity=(0.0, 0.0))
    base = base.replace(design=design, initial_position=_start(base))
    member = _Kept(base)
    centre, half = offered()[design].start_box(base)
    starts = [(-0.999999, 0.2), (0.0, 0.0), (0.6, -0.999999), (0.999999, 0.999999)]
    starts = [
        (float(centre[0] + fx * half[0]), float(centre[1] + fy * half[1])) for fx, fy in starts
    ]
    answers = []
    for x, y in [*starts, (0.14, -0.02)]:  # the last: kept by the quadratic design too
        expected = kept(base.replace(initial_position=(x, y)))
        assert member(x, y) == expected == pickle.loads(pickle.dumps(member))(x, y), (x, y)
        answers.append(expected)
    assert len(set(answers)) == (1 if design == "tv-asymmetric-blf" else 2), answers
    with pytest.raises(ValueError, match="at rest"):
        _Kept(base.replace(initial_velocity=(0.1, 0.0)))


def test_the_maps_integrator_is_loaded_ahead() -> None:
    """:func:`load_map_integrator` (which :func:`start_pool` hands to one process) leaves the maps'
    DOP853 compiled in the process that ran it, on the signature the maps call."""
    from verification.fastpath import _dop853
    from verification.search import load_map_integrator

    load_map_integrator()
    assert len(_dop853.keeps_region.signatures) == 1
    member = _member("constant-barrier")
    member(*member.base.initial_position)
    assert len(_dop853.keeps_region.signatures) == 1  # the map's call compiled nothing new


def _member(design: str):
    from verification.search._feasible import _Kept

    base = paper_static(law="sign-corrected", horizon=0.5, initial_velocity=(0.0, 0.0))
    return _Kept(base.replace(design=design, initial_position=_start(base)))


def test_a_run_the_maps_pair_does_not_settle_is_the_fast_paths() -> None:
    """Under the printed law the constant barrier's starts at rest at its box's corner are
    driven into the barrier: the maps' DOP853 hands the run back (neither completed nor
    left), and the answer is the fast path's, as its whole trace gives it."""
    from controller import initial_state
    from controller.designs import designs as offered
    from verification.fastpath import COMPLETED, LEFT_REGION, fast_path
    from verification.search import kept, kept_by_trace
    from verification.simulation import DEFAULT_ATOL, DEFAULT_RTOL

    base = paper_static(law="paper", horizon=4.0, initial_velocity=(0.0, 0.0))
    base = base.replace(design="constant-barrier", initial_position=_start(base))
    centre, half = offered()["constant-barrier"].start_box(base)
    corner = base.replace(initial_position=tuple(float(v) for v in centre + 0.9999 * half))
    status = fast_path(corner).keeps_region(
        initial_state(corner), corner.horizon, DEFAULT_RTOL, DEFAULT_ATOL, 10**6, 1e6
    )
    assert status not in (COMPLETED, LEFT_REGION)
    assert kept(corner) is kept_by_trace(corner) is False


def _feasible_of(area: float, uncertainty: float, guaranteed: float = 0.0) -> Feasible:
    empty = np.zeros(0)
    observed = AreaEstimate(area, uncertainty, empty, empty, np.zeros(0, bool), empty, empty)
    return Feasible("d", guaranteed, None, observed, ((0.0, 0.0), (1.0, 1.0)))


def test_the_torque_series_says_where_the_papers_design_beats_the_constant_barrier() -> None:
    """More, fewer or a tie (the difference within both uncertainties) per limit; no
    guaranteed area under a limit; the smallest limit from which on the paper's design has
    more at every larger one, and the largest at which it has not."""
    paper, constant = "tv-asymmetric-blf", "constant-barrier"
    series = {
        None: {paper: _feasible_of(9e-2, 0.0, 9e-2), constant: _feasible_of(4e-4, 0.0, 4e-4)},
        5.0: {paper: _feasible_of(1e-4, 1e-5), constant: _feasible_of(3e-4, 1e-5)},  # fewer
        10.0: {paper: _feasible_of(3.1e-4, 1e-5), constant: _feasible_of(3e-4, 1e-5)},  # tie
        20.0: {paper: _feasible_of(5e-2, 1e-3), constant: _feasible_of(4e-4, 1e-5)},
        50.0: {paper: _feasible_of(8e-2, 1e-3), constant: _feasible_of(4e-4, 1e-5)},
    }
    found = torque_series_to_json({"s": series}, 41, 8)["scenarios"]["s"]
    assert found["beats_constant_barrier"] == {
        "none": "more", "5": "fewer", "10": "tie", "20": "more", "50": "more"
    }  # fmt: skip
    assert found["beats_it_at_every_limit_from"] == 20.0
    assert found["largest_limit_it_does_not_beat_it"] == 10.0
    assert found["limits"]["none"][paper]["guaranteed_area"] == 9e-2
    assert found["limits"]["5"][paper]["guaranteed_area"] is None  # no theorem under a limit
    assert found["limits"]["20"][paper]["observed_ratio_to_constant_barrier"] == 5e-2 / 4e-4
    always = {k: {paper: v[paper], constant: _feasible_of(1e-6, 0.0)} for k, v in series.items()}
    assert (
        torque_series_to_json({"s": always}, 41, 8)["scenarios"]["s"][
            "largest_limit_it_does_not_beat_it"
        ]
        is None
    )


@pytest.mark.slow
def test_cli_feasible_runs_a_torque_series(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """A small series on one scenario: a limit far below what the law asks loses starts the
    unlimited set keeps, a limit far above changes none."""
    code = main(
        ["feasible", "--torque-limits", "0.2,1000", "--grid", "5", "--bisections", "2",
         "--scenario", "paper-static", "--design", "tv-asymmetric-blf", "--out", str(tmp_path)]
    )  # fmt: skip
    assert code == 0
    document = json.loads((tmp_path / "feasible-torque.json").read_text())
    limits = document["scenarios"]["paper-static"]["limits"]
    area = {k: v["tv-asymmetric-blf"]["observed_area"] for k, v in limits.items()}
    assert area["0.2"] < area["none"] and area["1000"] == area["none"]
    assert (tmp_path / "feasible-torque.png").stat().st_size > 0
    assert not (tmp_path / "feasible-set.json").exists()  # the series, not the maps
    need = json.loads((tmp_path / "torque-need.json").read_text())["scenarios"]["paper-static"]
    # Every start the series keeps without a limit needs less than 1000 N m: the same area.
    assert need["tv-asymmetric-blf"]["largest_peak"] < 1000
    assert (tmp_path / "torque-need-paper-static.png").stat().st_size > 0


def test_the_torque_a_start_needs_is_its_runs_peak_and_none_outside_the_set() -> None:
    """The grid's cell centres are the map's, each start's peak is the largest |tau_i| of its
    own run (simulated here again, alone), and a start whose run leaves the region has none."""
    from controller import paper_static
    from verification.search import torque_need
    from verification.simulation import simulate

    base = paper_static()
    need = torque_need(base, "tv-asymmetric-blf", grid=3)
    assert need.columns.tolist() == pytest.approx([-0.1, 0.0, 0.1])
    run = simulate(
        base.replace(law="sign-corrected", initial_position=(0.1, -0.1), initial_velocity=(0, 0))
    )
    expected = np.abs(np.asarray(run.tau)).max(axis=0)
    assert need.peak[0, 2].tolist() == expected.tolist()
    assert need.kept.all()
    leaves = torque_need(base, "quadratic", grid=3)  # its theorem does not keep x inside
    assert not leaves.kept[0, 0] and np.isnan(leaves.peak[0, 0]).all()
    assert leaves.summary()["kept"] == int(leaves.kept.sum())
    with pytest.raises(ValueError, match="grid >= 1"):
        torque_need(base, "quadratic", grid=0)


def test_the_report_shows_the_series_and_the_torque_need_written_beside_it(
    tmp_path: Path,
) -> None:
    """reproduce's README gains the torque tables where the series wrote its files, and says
    per scenario whether the paper's design beats the constant barrier at every limit."""
    from controller import paper_static
    from verification.outputs import write_torque_series

    write_torque_series(
        {"paper-static": paper_static()},
        tmp_path,
        limits=(0.2,),
        designs=("tv-asymmetric-blf", "constant-barrier"),
        grid=3,
        bisections=1,
    )
    argv = ["reproduce", "--scenario", "paper-static", "--feasible-grid", "0"]
    assert main([*argv, "--out", str(tmp_path)]) == 0
    text = (tmp_path / "README.md").read_text()
    series = json.loads((tmp_path / "feasible-torque.json").read_text())["scenarios"]
    beats = series["paper-static"]["beats_constant_barrier"]
    assert "## The headline under torque limits" in text
    assert "| paper-static | 0.2 |" in text and f"| {beats['0.2']} |" in text
    assert "## The torque each feasible start needs" in text
    assert "![the torque each start needs, paper-static](torque-need-paper-static.png)" in text
