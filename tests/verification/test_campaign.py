"""Campaigns: the matrix, a tiny run on a local cluster and on a scheduler, resuming, crashes."""

from __future__ import annotations

import json
import os
import subprocess
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

import verification
from verification import campaign
from verification.campaign import CampaignError, Cell, matrix
from verification.cli import main

TINY = [
    "--scenarios",
    "paper-static",
    "--laws",
    "sign-corrected,paper",
    "--properties",
    "bounded,lyapunov",
    "--examples",
    "3",
    "--iid",
    "5",
    "--horizon",
    "1",
    "--designs",
    "tv-asymmetric-blf",
]


def _cells(out: Path) -> list[dict[str, object]]:
    document = json.loads((out / "campaign.json").read_text())
    cells: list[dict[str, object]] = document["cells"]
    return cells


def test_the_default_matrix_is_the_claims_matrix() -> None:
    cells = matrix({})
    assert {(c.design, c.scenario, c.law, c.seed) for c in cells} == {
        (design, s, law, 1)
        for design in ("tv-asymmetric-blf", "constant-barrier", "quadratic")
        for s in ("paper-static", "paper-dynamic")
        for law in ("paper", "sign-corrected")
    }
    assert all(len(c.properties) == 8 for c in cells)
    assert len({c.id for c in cells}) == 12
    # The constant barrier cannot start at the paper's origin: its cells start at xd(0).
    (constant,) = [
        c for c in cells
        if (c.design, c.scenario, c.law) == ("constant-barrier", "paper-static", "paper")
    ]  # fmt: skip
    assert constant.base().initial_position == (0.14, 0.0)
    sized = matrix({"seeds": 3, "laws": ["paper"], "examples": 7, "iid": 100})
    assert [
        c.seed for c in sized if (c.design, c.scenario) == ("tv-asymmetric-blf", "paper-static")
    ] == [1, 2, 3]
    assert not {c.id for c in sized} & {c.id for c in cells}  # another size, another cell


def test_torque_limits_add_a_cell_per_limit_and_leave_the_ideal_cells_as_they_were() -> None:
    """The claims' column group per limit comes from these cells; the ideal cells keep their
    ids (the committed campaign's folders) because an absent limit is not hashed."""
    ideal = matrix({"designs": ["tv-asymmetric-blf"], "iid": 2000})
    limited = matrix({"designs": ["tv-asymmetric-blf"], "iid": 2000, "torque_limits": "50,5"})
    assert [c.id for c in limited[: len(ideal)]] == [c.id for c in ideal]
    extra = limited[len(ideal) :]
    assert [c.torque_limit for c in extra] == [5.0] * 4 + [50.0] * 4
    assert all("-tau5-" in c.id for c in extra[:4])
    assert extra[0].base().torque_limit == (5.0, 5.0)
    assert ideal[0].base().torque_limit is None
    assert "torque_limit" not in ideal[0].axes() and extra[0].axes()["torque_limit"] == 5.0


@pytest.mark.parametrize(
    ("settings", "named"),
    [
        ({"torque_limits": [-5]}, "torque_limits: -5 N m cannot run: torque limits"),
        ({"torque_limits": ["x"]}, "torque_limits"),
        ({"torque_limits": [2e6]}, "torque_limits: 2e"),
        ({"laws": ["nope"]}, "laws"),
        ({"designs": []}, "designs"),
        ({"seeds": 0}, "seeds"),
        ({"examples": True}, "examples"),
        ({"horizon": -1.0}, "horizon"),
        ({"colour": "red"}, "colour"),
    ],
)
def test_a_campaign_that_cannot_run_is_refused_naming_the_key(
    settings: dict[str, object], named: str
) -> None:
    with pytest.raises(CampaignError, match=named):
        matrix(settings)


def test_a_config_file_describes_the_matrix_and_bad_input_exits_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    config = tmp_path / "campaign.toml"
    config.write_text(
        'designs = ["tv-asymmetric-blf"]\nlaws = ["paper"]\nscenarios = ["paper-dynamic"]\n'
        "seeds = 2\niid = 10\n"
    )
    cells = matrix(campaign.load_config(config))
    assert [(c.scenario, c.law, c.seed, c.iid) for c in cells] == [
        ("paper-dynamic", "paper", 1, 10),
        ("paper-dynamic", "paper", 2, 10),
    ]
    config.write_text("workerz = 2\n")
    assert main(["campaign", "--out", str(tmp_path / "c"), "--config", str(config)]) == 2
    assert "workerz" in capsys.readouterr().err
    assert main(["campaign", "--out", str(tmp_path / "c"), "--laws", "nope"]) == 2
    assert main(["campaign", "--out", str(tmp_path / "c"), "--iid", "-1"]) == 2


def test_a_tiny_campaign_runs_on_two_local_workers_and_resumes(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "campaign"
    # The printed law violates both properties on paper-static: exit 1, confirmed.
    assert main(["campaign", "--out", str(out), "--workers", "2", *TINY]) == 1
    first = capsys.readouterr().out
    assert "2 cells run, 0 already finished, 0 crashed" in first
    cells = _cells(out)
    assert {c["law"] for c in cells} == {"paper", "sign-corrected"}
    for entry in cells:
        assert entry["state"] == "finished"
        for figure in entry["properties"].values():  # type: ignore[attr-defined]
            assert figure["iid"]["n"] + figure["iid"]["inconclusive"] == 5
        summary = json.loads((out / "cells" / str(entry["id"]) / "summary.json").read_text())
        assert summary["cell"]["examples"] == 3 and summary["iid"]["drawn"] == 5
        assert summary["coverage"]["iid"]["scenarios"] == 5
    corrected = next(c for c in cells if c["law"] == "sign-corrected")
    assert corrected["properties"]["bounded"]["status"] == "holds"  # type: ignore[index]
    claims = (out / "claims.md").read_text()
    assert "i.i.d. 0 of 5; p ≤ 4.5e-1" in claims
    stamps = {p: p.stat().st_mtime_ns for p in out.glob("cells/*/summary.json")}
    # A second run of the same campaign runs no finished cell.
    assert main(["campaign", "--out", str(out), "--workers", "2", *TINY]) == 1
    assert "0 cells run, 2 already finished" in capsys.readouterr().out
    assert {p: p.stat().st_mtime_ns for p in out.glob("cells/*/summary.json")} == stamps
    # With every cell finished nothing is started or reached: not even a scheduler that is
    # not there (nothing listens on port 9).
    (out / "claims.md").unlink()
    unreachable = ["--scheduler", "tcp://127.0.0.1:9"]
    assert main(["campaign", "--out", str(out), *unreachable, *TINY]) == 1
    assert "0 cells run, 2 already finished" in capsys.readouterr().out
    assert "i.i.d. 0 of 5; p ≤ 4.5e-1" in (out / "claims.md").read_text()
    # The tables are rendered again only when what they are rendered from changed.
    table = (out / "claims.md").stat().st_mtime_ns
    assert main(["campaign", "--out", str(out), *unreachable, *TINY]) == 1
    assert (out / "claims.md").stat().st_mtime_ns == table
    summary = next(out.glob("cells/*/summary.json"))
    summary.write_text(summary.read_text() + " ")  # the same summary, other bytes
    assert main(["campaign", "--out", str(out), *unreachable, *TINY]) == 1
    assert (out / "claims.md").stat().st_mtime_ns != table


def test_a_crashed_cell_is_reported_and_redone_by_the_next_run(tmp_path: Path) -> None:
    from distributed import Client, LocalCluster

    broken = Cell("tv-asymmetric-blf", "paper", "no-such-scenario", ("bounded",), 1, 1)
    with (
        LocalCluster(n_workers=1, processes=False, dashboard_address=None) as cluster,
        Client(cluster) as client,
    ):
        outcome = campaign.run_campaign([broken], tmp_path, client)
        assert set(outcome.crashed) == {broken.id}
        assert "no-such-scenario" in outcome.crashed[broken.id]
        assert campaign.exit_status([broken], tmp_path, outcome) == 3
        assert _cells(tmp_path) == [
            {"id": broken.id, "state": "crashed", "error": outcome.crashed[broken.id]}
        ]
        again = campaign.run_campaign([broken], tmp_path, client)
        assert set(again.crashed) == {broken.id} and not again.skipped


def _wait_for(path: Path, process: subprocess.Popen[bytes], seconds: float) -> None:
    end = time.monotonic() + seconds
    while not path.exists():
        if process.poll() is not None or time.monotonic() > end:
            raise RuntimeError(f"the dask process did not start ({process.returncode})")
        time.sleep(0.2)


@pytest.fixture
def scheduler(tmp_path: Path) -> Iterator[str]:
    """A ``dask scheduler`` and one ``dask worker`` on 127.0.0.1, stopped after the test."""
    root = str(Path(verification.__file__).parent.parent)
    env = {**os.environ, "PYTHONPATH": root, "NUMBA_NUM_THREADS": "1"}
    file = tmp_path / "scheduler.json"
    started: list[subprocess.Popen[bytes]] = []
    try:
        started.append(
            subprocess.Popen(
                [
                    "dask",
                    "scheduler",
                    "--host",
                    "127.0.0.1",
                    "--port",
                    "0",
                    "--no-dashboard",
                    "--scheduler-file",
                    str(file),
                ],
                env=env,
                stdout=subprocess.DEVNULL,
                stderr=subprocess.DEVNULL,
            )
        )
        _wait_for(file, started[0], 30)
        address = json.loads(file.read_text())["address"]
        started.append(
            subprocess.Popen(
                [
                    "dask",
                    "worker",
                    address,
                    "--host",
                    "127.0.0.1",
                    "--nthreads",
                    "1",
                    "--nworkers",
                    "1",
                    "--no-dashboard",
                    "--local-directory",
                    str(tmp_path / "worker"),
                ],
                env=env,
                stdout=subprocess.DEVNULL,
                stderr=subprocess.DEVNULL,
            )
        )
        yield str(address)
    finally:
        for process in reversed(started):
            process.terminate()
            try:
                process.wait(timeout=15)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait(timeout=5)


def test_the_same_campaign_runs_through_a_scheduler_address(
    tmp_path: Path, scheduler: str, capsys: pytest.CaptureFixture[str]
) -> None:
    assert scheduler.startswith("tcp://127.0.0.1:")
    out = tmp_path / "remote"
    tiny = [*TINY[:2], "--laws", "sign-corrected", *TINY[4:]]
    assert main(["campaign", "--out", str(out), "--scheduler", scheduler, *tiny]) == 0
    assert "1 cells run, 0 already finished, 0 crashed" in capsys.readouterr().out
    (entry,) = _cells(out)
    assert entry["state"] == "finished" and entry["law"] == "sign-corrected"


def test_workers_report_progress_and_force_redoes_a_finished_cell(tmp_path: Path) -> None:
    from distributed import Client, LocalCluster

    cell = Cell("tv-asymmetric-blf", "sign-corrected", "paper-static", ("bounded",), 1, 2, 2, 1.0)
    seen: list[tuple[str, str, int]] = []
    with (
        LocalCluster(n_workers=1, processes=False, dashboard_address=None) as cluster,
        Client(cluster) as client,
    ):
        report = campaign.run_campaign
        first = report([cell], tmp_path, client, on_progress=lambda *e: seen.append(e))
        assert first.ran == (cell.id,) and not first.crashed
        end = time.monotonic() + 10
        while not seen and time.monotonic() < end:  # events travel through the scheduler
            time.sleep(0.1)
        assert seen and all(e[0] == cell.id and e[2] >= 0 for e in seen)
        assert report([cell], tmp_path, client).skipped == (cell.id,)
        assert report([cell], tmp_path, client, force=True).ran == (cell.id,)


def test_a_redone_cell_keeps_no_file_of_its_previous_run(tmp_path: Path) -> None:
    cell = Cell("tv-asymmetric-blf", "paper", "paper-static", ("bounded",), 1, 1)
    folder = tmp_path / "cells" / cell.id
    folder.mkdir(parents=True)
    (folder / "bounded-old.json").write_text("{}")
    (folder / "crash.txt").write_text("an earlier crash")
    summary = {
        **{"scenario": cell.scenario, "law": cell.law, "seed": 1, "examples": 1, "seconds": 0.1},
        **{"state": "finished", "cell": {"id": cell.id, **cell.axes()}, "properties": {}},
    }
    campaign._save(tmp_path, campaign.CellResult(cell, summary, {"bounded-new.json": b"{}"}))
    assert sorted(p.name for p in folder.iterdir()) == ["bounded-new.json", "summary.json"]
    assert campaign.finished(tmp_path, cell)


def test_the_source_digest_covers_every_module_of_the_subpackages() -> None:
    """A worker whose copy of a subpackage differs (the fast path's kernel, a search) must be
    refused like one whose top-level module differs."""
    names = {name for name, _ in campaign.source_files()}
    root = Path(campaign.__file__).parents[1]
    on_disk = {
        p.relative_to(root).as_posix()
        for package in ("controller", "verification")
        for p in (root / package).rglob("*.py")
    }
    assert names == on_disk
    assert {"verification/fastpath/_kernel.py", "verification/search/_check.py"} <= names


def test_a_worker_with_other_sources_refuses_the_cell() -> None:
    cell = Cell("tv-asymmetric-blf", "paper", "paper-static", ("bounded",), 1, 1)
    assert len(campaign.source_digest()) == 64
    with pytest.raises(RuntimeError, match="other harness sources"):
        campaign.run_cell(cell, "0" * 64)


def test_cells_are_submitted_longest_first_by_their_last_measured_seconds(tmp_path: Path) -> None:
    """A cell never run comes first (nothing says it is short), then the measured ones from
    the longest down: the makespan's tail is not one long cell started last."""
    cells = matrix({"designs": ["tv-asymmetric-blf", "quadratic"], "laws": ["sign-corrected"]})
    assert len(cells) == 4
    for cell, seconds in zip(cells[1:], (40.0, 410.0, 90.0), strict=True):
        folder = tmp_path / "cells" / cell.id
        folder.mkdir(parents=True)
        axes = {"scenario": cell.scenario, "law": cell.law, "seed": 1, "examples": 1}
        summary = {**axes, "state": "finished", "seconds": seconds, "properties": {}}
        (folder / "summary.json").write_text(json.dumps(summary))
    ordered = campaign.submission_order(cells, tmp_path)
    assert ordered == [cells[0], cells[2], cells[3], cells[1]]
    assert campaign.measured_seconds(tmp_path, cells[0]) is None


def test_cells_never_run_go_costliest_first_by_their_base_run(tmp_path: Path) -> None:
    """Without measured seconds, the cells whose base run takes the most evaluations go first:
    the constant barrier's ringing run before the quadratic design's."""
    cells = matrix(
        {
            "designs": ["quadratic", "constant-barrier"],
            "laws": ["paper"],
            "scenarios": ["paper-static"],
        }
    )
    assert [c.design for c in cells] == ["quadratic", "constant-barrier"]
    costs = [campaign.base_evaluations(c) for c in cells]
    assert costs[1] > 5 * costs[0]
    assert campaign.submission_order(cells, tmp_path, campaign.base_evaluations) == cells[::-1]
    assert campaign.submission_order(cells, tmp_path) == cells
