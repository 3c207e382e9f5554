"""The command line: listings, exit statuses, files, replay, interruption, locking."""

from __future__ import annotations

import json
import os
import stat
import subprocess
from pathlib import Path

import pytest
from helpers import CELLS, run_python

import verification.iid
import verification.properties
import verification.search
from controller import Gains, paper_static
from verification.catalog import CLOSED_OUTPUT, UNDECIDED
from verification.cli import main
from verification.files import exclusive

FAST = ["--examples", "3", "--horizon", "2", "--properties", "barrier"]


def one_error_line(capsys: pytest.CaptureFixture[str]) -> str:
    """The whole stderr of a refused command: exactly one line, starting with ``error:``."""
    err = capsys.readouterr().err.strip()
    assert err.startswith("error:") and "\n" not in err, err
    assert "Traceback" not in err
    return err


def test_laws_and_scenarios_are_listed_name_first(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["laws"]) == 0
    laws = [line.split("\t")[0] for line in capsys.readouterr().out.splitlines()]
    assert laws[:2] == ["paper", "sign-corrected"] and "mutant-kv-sign" in laws
    assert main(["scenarios"]) == 0
    assert [line.split("\t")[0] for line in capsys.readouterr().out.splitlines()] == [
        "paper-static",
        "paper-dynamic",
    ]


def test_check_exit_statuses_summary_and_relative_paths(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    holds = tmp_path / "holds"
    args = ["check", "--law", "sign-corrected", "--examples", "5", "--properties", "barrier"]
    assert main([*args, "--out", str(holds)]) == 0
    summary = json.loads((holds / "summary.json").read_text())
    assert summary["state"] == "finished" and summary["examples_per_search"] == 5
    assert summary["properties"]["barrier"]["status"] == "holds"
    assert summary["properties"]["barrier"]["examples"] >= 1

    broken = tmp_path / "broken"
    law = ["--law", "mutant-coupling-dropped"]
    assert main(["check", *law, *FAST, "--out", str(broken)]) == 1
    entry = json.loads((broken / "summary.json").read_text())["properties"]["barrier"]
    assert entry["status"] == "violated" and entry["confirmed"] is True
    # Paths are relative to the summary's folder, so the folder can be moved.
    assert "/" not in entry["json"] and "/" not in entry["recording"]
    moved = tmp_path / "elsewhere"
    broken.rename(moved)
    capsys.readouterr()
    monkeypatch.chdir(tmp_path.parent)
    opened: list[list[str]] = []
    monkeypatch.setattr(subprocess, "run", lambda argv, check: opened.append(argv))
    assert main(["replay", str(moved / entry["json"]), "--viewer"]) == 1
    out = capsys.readouterr().out
    assert "re-check by DOP853" in out and "confirmed" in out
    assert opened and opened[0][-1] == str(moved / entry["recording"])
    assert opened[0][opened[0].index("--bind") + 1] == "127.0.0.1"


def test_output_files_have_ordinary_permissions(tmp_path: Path) -> None:
    assert main(["check", "--law", "mutant-coupling-dropped", *FAST, "--out", str(tmp_path)]) == 1
    mask = os.umask(0)
    os.umask(mask)
    for path in tmp_path.iterdir():
        if not path.name.startswith("."):
            assert stat.S_IMODE(path.stat().st_mode) == 0o666 & ~mask, path


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["check", "--properties", "nonsense"], "unknown properties ['nonsense']"),
        (["check", "--properties", ","], "names no property"),
        (["check", "--examples", "0"], "must be at least 1, got 0"),
        (["check", "--examples", "two"], "not an integer"),
        (["check", "--horizon", "0"], "must be a positive number of seconds, got 0"),
        (["check", "--horizon", "-1"], "got -1"),
        (["check", "--horizon", "nan"], "got nan"),
        (["check", "--law", "nope"], "invalid choice: 'nope'"),
        (["mutants", "--examples", "0"], "must be at least 1"),
        (["reproduce", "--rtol", "0"], "rtol = 0.0 is outside"),
        (["reproduce", "--rtol", "1"], "rtol = 1.0 is outside"),
        (["nonsense"], "invalid choice"),
        ([], "required"),
    ],
)
def test_bad_usage_exits_2_with_one_line(
    argv: list[str], message: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = ["--out", str(tmp_path / "out")] if argv and argv[0] in ("check", "mutants") else []
    assert main([*argv, *out]) == 2
    assert message in one_error_line(capsys)
    assert not (tmp_path / "out").exists(), "refused before any work"


@pytest.mark.parametrize("where", ["a file", "under a file"])
def test_an_unwritable_out_is_refused_before_the_search(
    where: str, tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    blocker = tmp_path / "blocker"
    blocker.write_text("")
    out = blocker if where == "a file" else blocker / "out"
    monkeypatch.setattr(verification.search, "run_check", pytest.fail)  # no search may start
    assert main(["check", "--out", str(out)]) == 2
    assert "cannot write to --out" in one_error_line(capsys)


RECORDS = {
    "not json": "{",
    "a list": "[1, 2]",
    "no scenario": json.dumps({"property": "barrier"}),
    "scenario a list": json.dumps({"property": "barrier", "scenario": [1]}),
    "unknown property": json.dumps({"property": "nope", "scenario": {}}),
    "unknown shape": json.dumps(
        {"property": "barrier", "scenario": {"constraint": {"type": "Triangle"}}}
    ),
    "one-element position": json.dumps(
        {"property": "barrier", "scenario": {"initial_position": [0.1]}}
    ),
    "unknown field": json.dumps({"property": "barrier", "scenario": {"colour": "red"}}),
    "refused scenario": json.dumps(
        {"property": "barrier", "scenario": {"initial_position": [0.5, 0.0]}}
    ),
    "states missing": json.dumps({"property": "alpha_c1", "scenario": {}}),
    "states misshapen": json.dumps(
        {"property": "alpha_c1", "scenario": {}, "states": {"t": [0.0], "y": [[0.0] * 5]}}
    ),
}


@pytest.mark.parametrize("kind", RECORDS)
def test_malformed_replay_files_exit_2_with_one_line(
    kind: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "record.json"
    path.write_text(RECORDS[kind])
    assert main(["replay", str(path)]) == 2
    assert str(path) in one_error_line(capsys) or kind == "refused scenario"


def test_replay_of_a_missing_file_or_recording_exits_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["replay", str(tmp_path / "missing.json")]) == 2
    one_error_line(capsys)
    path = tmp_path / "record.json"
    path.write_text(json.dumps({"property": "barrier", "scenario": {}, "recording": "gone.rrd"}))
    assert main(["replay", str(path), "--viewer"]) == 2
    assert "no recording beside" in one_error_line(capsys)


@pytest.mark.parametrize("content", ["", "{", "[]", '{"scenario": "x"}', '{"properties": 1}'])
def test_claims_on_a_corrupt_summary_exits_2(
    content: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / "search").mkdir()
    (tmp_path / "search" / "summary.json").write_text(content)
    assert main(["claims", str(tmp_path), "--out", str(tmp_path / "claims.md")]) == 2
    assert "summary.json is not a summary" in one_error_line(capsys)
    assert main(["claims", str(tmp_path / "empty"), "--out", str(tmp_path / "c.md")]) == 2
    assert "no summary.json in" in one_error_line(capsys)


def _summary(scenario: str, entries: dict[str, dict[str, object]]) -> str:
    return json.dumps(
        {
            "scenario": scenario,
            "law": "sign-corrected",
            "seed": 0,
            "examples": 3,
            "seconds": 1.0,
            "properties": entries,
        }
    )


def test_claims_merges_summaries_of_different_properties(tmp_path: Path) -> None:
    for name, entries in {
        "a": {"barrier": {"status": "holds", "min_margin": 0.5}},
        "b": {
            "region": {
                "status": "violated",
                "min_margin": -0.01,
                "json": "region-1.json",
                "time": 0.0,
            }
        },
    }.items():
        (tmp_path / "checks" / name).mkdir(parents=True)
        (tmp_path / "checks" / name / "summary.json").write_text(_summary(name, entries))
    (tmp_path / "checks" / "b" / "region-1.json").write_text("{}")
    out = tmp_path / "reports" / "claims.md"
    assert main(["claims", str(tmp_path / "checks"), "--out", str(out)]) == 0
    lines = out.read_text().splitlines()
    searches = lines[lines.index("## Searches") :]
    barrier = next(line for line in searches if line.startswith("| `barrier`"))
    region = next(line for line in searches if line.startswith("| `region`"))
    # The designs' matrix merges the two searches: one holds, the other did not check it.
    compared = lines[lines.index("## Designs compared") : lines.index("## Searches")]
    assert next(line for line in compared if line.startswith("| `barrier`")).count("holds") == 1
    assert "**holds**" in barrier and barrier.endswith("not checked |")
    assert "not checked" in region and "(../checks/b/region-1.json)" in region


def test_an_internal_error_exits_3_with_its_traceback(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    def broken(*args: object, **kwargs: object) -> None:
        raise RuntimeError("a bug in the harness")

    monkeypatch.setattr(verification.search, "run_check", broken)
    assert main(["check", "--out", str(tmp_path)]) == 3
    err = capsys.readouterr().err
    assert "Traceback" in err and "a bug in the harness" in err and "exit 3" in err


def _numba_interrupted() -> None:
    """What an interrupt that lands inside a compiled call raises: numba's dispatcher finds
    the ``KeyboardInterrupt`` set on return and raises ``SystemError`` from it."""
    try:
        raise KeyboardInterrupt
    except KeyboardInterrupt:
        raise SystemError(
            "CPUDispatcher(integrate) returned a result with an exception set"
        ) from None


@pytest.mark.parametrize("where", ["in Python", "inside a compiled call"])
def test_an_interrupted_check_exits_130_and_keeps_a_summary(
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
    where: str,
) -> None:
    import verification.rechecks._audit

    calls = []
    real = verification.rechecks._audit.simulate

    def interrupted_later(*args: object, **kwargs: object) -> object:
        calls.append(1)
        if len(calls) == 3:
            if where == "in Python":
                raise KeyboardInterrupt
            _numba_interrupted()
        return real(*args, **kwargs)  # type: ignore[arg-type]

    monkeypatch.setattr(verification.rechecks._audit, "simulate", interrupted_later)
    argv = ["check", "--law", "sign-corrected", "--examples", "3", "--horizon", "2"]
    assert main([*argv, "--properties", "barrier,constraint", "--out", str(tmp_path)]) == 130
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["state"] == "interrupted"
    barrier, constraint = (summary["properties"][n] for n in ("barrier", "constraint"))
    assert barrier["status"] == "interrupted" and barrier["examples"] == 2
    assert constraint["status"] == "not searched"
    assert "Traceback" not in capsys.readouterr().err


def test_two_checks_never_write_one_folder_at_once(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    with exclusive(tmp_path):
        assert main(["check", *FAST, "--out", str(tmp_path)]) == 2
    assert "another run is writing to" in one_error_line(capsys)
    assert not (tmp_path / "summary.json").exists()


def test_help_shows_defaults_exit_codes_and_what_examples_means(
    capsys: pytest.CaptureFixture[str],
) -> None:
    assert main(["check", "--help"]) == 0
    text = " ".join(capsys.readouterr().out.split())
    assert "(default: 200)" in text and "per property's search" in text
    assert "exit status: 0" in text and "130 interrupted" in text


def test_a_harness_defect_exits_3_loudly(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    from verification.search import CheckSummary, PropertyResult

    def defect(*args: object, **kwargs: object) -> CheckSummary:
        result = PropertyResult("barrier", "claim", "harness defect", 3, -1.0, None, 1)
        return CheckSummary("paper-static", "paper", 0, 3, 3, 0.1, {"barrier": result})

    monkeypatch.setattr(verification.search, "run_check", defect)
    assert main(["check", "--out", str(tmp_path)]) == 3
    assert "HARNESS DEFECT" in capsys.readouterr().err


@pytest.mark.parametrize("argv", [["laws"], ["scenarios"], ["designs"], ["check", "--help"]])
def test_listings_and_help_load_no_heavy_module(argv: list[str]) -> None:
    """Start-up: a command that needs no simulation loads no kernel, solver, viewer or plots."""

    heavy = ("numba", "scipy.integrate", "rerun", "matplotlib", "hypothesis")
    code = (
        "import sys\nfrom verification.cli import main\n"
        f"status = main({argv!r})\n"
        f"print([m for m in {heavy!r} if m in sys.modules])\n"
    )
    result = run_python(code)
    assert result.stdout.strip().splitlines()[-1] == "[]", result.stdout


def test_a_check_on_cached_kernels_loads_no_compiler_registries(tmp_path: Path) -> None:
    """A check that finds, re-checks and records a barrier violation with every kernel in
    numba's cache (the first run puts them there) imports neither the registries numba's
    compiler needs nor, through their BLAS check, ``scipy.linalg`` (their cost at start-up is on
    docs/explanation/performance.md).

    A run that compiles imports them, rightly; while another test process fills the same cache,
    a later run may still find an entry missing, so the runs go on (four at most) until one
    loads every kernel from the cache. Where cache loads import the registries, none passes."""

    code = (
        "import sys\nfrom verification.cli import main\n"
        "status = main(['check', '--scenario', 'paper-static', '--law', 'paper', '--properties',"
        " 'barrier', '--examples', '20', '--seed', '1', '--out', sys.argv[1]])\n"
        "print(status, 'numba.np.arraymath' in sys.modules, 'scipy.linalg' in sys.modules)\n"
    )
    for run in range(4):
        result = run_python(code, str(tmp_path / str(run)))
        if run > 0 and result.stdout.strip().splitlines()[-1] == "1 False False":
            break
    assert result.stdout.strip().splitlines()[-1] == "1 False False", result.stdout
    assert "CONFIRMED" in result.stdout, result.stdout


def test_a_confirmed_barrier_counterexample_loads_no_scipy_solver(tmp_path: Path) -> None:
    """A check that finds, re-checks and records a barrier violation (the re-check's DOP853 is
    compiled) never imports ``scipy.integrate``, 0.4 s of its start-up."""

    code = (
        "import sys\nfrom verification.cli import main\n"
        "status = main(['check', '--scenario', 'paper-static', '--law', 'paper', '--properties',"
        f" 'barrier', '--examples', '20', '--seed', '1', '--out', {str(tmp_path)!r}])\n"
        "print(status, 'scipy.integrate' in sys.modules)\n"
    )
    result = run_python(code)
    assert result.stdout.strip().splitlines()[-1] == "1 False", result.stdout
    assert "CONFIRMED" in result.stdout, result.stdout


def test_a_later_disagreement_reaches_the_summary(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """``replay --independent`` re-simulates on controller/ and writes its verdict into the
    counterexample and the summary beside it; a disagreement found then turns the property
    into ``harness defect``, whatever the search concluded."""
    from verification.rechecks import Faithfulness
    from verification.search import amend, run_check

    out = tmp_path / "printed"
    base = paper_static(gains=Gains(Kv=(1e-3, 1e-3)), horizon=4.0)  # barrier at t = 2.6 s
    summary = run_check(
        base, scenario_name="weak-damping", law="paper", examples=3, seed=0, out=out,
        names=("barrier",),
    )  # fmt: skip
    (out / "summary.json").write_text(json.dumps(summary.to_json()))
    entry = json.loads((out / "summary.json").read_text())["properties"]["barrier"]
    record_path = out / entry["json"]
    assert "along the DOP853 re-check" in entry["faithfulness"]
    capsys.readouterr()
    assert main(["replay", str(record_path), "--independent"]) == 1
    assert "controller rhs" in capsys.readouterr().out
    record = json.loads(record_path.read_text())
    assert record["faithfulness"]["verdict"] == "agrees"
    assert "controller rhs" in record["faithfulness"]["method"]
    entry = json.loads((out / "summary.json").read_text())["properties"]["barrier"]
    assert entry["status"] == "violated" and "controller rhs" in entry["faithfulness"]

    amend(record_path, Faithfulness("disagrees", "controller rhs", "not violated"))
    record = json.loads(record_path.read_text())
    assert record["outcome"] == "disagreement" and record["confirmed"] is False
    entry = json.loads((out / "summary.json").read_text())["properties"]["barrier"]
    assert entry["status"] == "harness defect" and entry["outcome"] == "disagreement"
    assert entry["checked"][0]["outcome"] == "disagreement"


def test_an_undecided_property_exits_with_its_own_status(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """A bounce deeper than the gap coordinates follow (3000 m/s outward, V2(0) = 6e6) is
    neither shown a crossing nor an artifact: unresolved, and the check exits 5, not 0 (every
    property holds) and not 1 (a confirmed violation)."""
    start = ["--initial-position", "0.149,0", "--initial-velocity", "3000,0", "--horizon", "1"]
    argv = ["check", "--law", "sign-corrected", "--properties", "barrier", "--examples", "2"]
    assert main([*argv, *start, "--out", str(tmp_path)]) == UNDECIDED == 5
    assert "UNDECIDED: barrier unresolved (exit 5)" in capsys.readouterr().err
    entry = json.loads((tmp_path / "summary.json").read_text())["properties"]["barrier"]
    assert entry["status"] == "unresolved" and entry["outcome"] == "unresolvable"
    assert main(["replay", str(tmp_path / entry["json"])]) == 5


def test_a_finding_and_its_summary_stay_whatever_fails_after_it(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    """A kernel whose limits are nan: the barrier is found violated at once, the audit finds
    the fast path unfaithful (exit 3), and the coverage of undefined signals is reported, not
    a crash. A later failure leaves the summary of what was found, marked crashed."""
    from verification.fastpath import HARNESS_DEFECTS

    nan = next(d for d in HARNESS_DEFECTS if d.name == "limits-nan")
    argv = ["check", "--law", nan.planted_law, *FAST, "--iid", "3"]
    assert main([*argv, "--out", str(tmp_path / "nan")]) == 3
    summary = json.loads((tmp_path / "nan" / "summary.json").read_text())
    assert summary["state"] == "finished" and summary["audit"]["verdict"] == "disagrees"
    assert summary["properties"]["barrier"]["status"] == "harness defect"
    assert (tmp_path / "nan" / summary["properties"]["barrier"]["json"]).is_file()

    def broken(*args: object, **kwargs: object) -> None:
        raise RuntimeError("a bug after the searches")

    monkeypatch.setattr(verification.iid, "run_iid", broken)  # the phase after the searches
    assert main(["check", "--law", "mutant-coupling-dropped", *FAST, "--iid", "3",
                 "--out", str(tmp_path / "late")]) == 3  # fmt: skip
    summary = json.loads((tmp_path / "late" / "summary.json").read_text())
    assert summary["state"] == "crashed" and "a bug after the searches" in summary["crash"]
    barrier = summary["properties"]["barrier"]
    assert barrier["status"] == "violated" and (tmp_path / "late" / barrier["json"]).is_file()
    assert "Traceback" in capsys.readouterr().err


def test_a_reader_that_closes_the_output_early_ends_the_command_quietly() -> None:
    import subprocess
    import sys

    listing = subprocess.Popen(
        [sys.executable, "-m", "verification", "laws"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    assert listing.stdout is not None and listing.stderr is not None
    listing.stdout.close()  # before the command writes: every write finds no reader
    err = listing.stderr.read().decode()
    assert listing.wait() == CLOSED_OUTPUT and "Traceback" not in err, err


def test_the_command_lines_default_design_is_the_controllers() -> None:
    """The command line names the default design without loading the controller (--help)."""
    from controller.designs import DEFAULT
    from verification import cli

    assert cli.DEFAULT_DESIGN == DEFAULT


def test_top_level_help_loads_neither_numpy_nor_the_controller() -> None:

    probe = (
        "import sys\n"
        "from verification.cli import main\n"
        "code = main(['--help'])\n"
        "print(code, 'numpy' in sys.modules, 'controller' in sys.modules)\n"
    )
    found = run_python(probe)
    assert found.stdout.split()[-3:] == ["0", "False", "False"], found.stdout + found.stderr


@pytest.mark.parametrize(
    ("defect", "law", "argv", "reason"),
    [
        # a false windowed requirement: the half the run skipped is where it fails
        ("half-horizon", "sign-corrected", ["--horizon", "4", "--require",
                                            "late: always[2.5:4] (abs(z1) < 1e-9)"],
         "does not cover its interval"),
        # the printed law's real barrier violation, re-checked by a DOP853 that stops at 3 ms
        ("short-recheck", "paper", ["--properties", "barrier", "--no-shrink"],
         "does not cover its interval"),
        # the first example's run raises inside the compiled integrator
        ("singular-plant", "sign-corrected", ["--properties", "barrier"],
         "raised ZeroDivisionError"),
    ],
    ids=["half-horizon", "short-recheck", "singular-plant"],
)  # fmt: skip
def test_a_run_the_harness_got_wrong_is_a_harness_defect(
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    defect: str,
    law: str,
    argv: list[str],
    reason: str,
) -> None:
    """An integrator that reports a run completed before the end of its interval, on the fast
    path or in the re-check, or that raises inside compiled code: every status that rests on
    it is a harness defect (exit 3), never holds or spurious-only (exit 0), and the summary
    names the run and its scenario."""
    from verification.fastpath import HARNESS_DEFECTS

    planted = next(d for d in HARNESS_DEFECTS if d.name == defect)
    assert planted.law == law
    out = tmp_path / defect
    code = main(
        ["check", "--law", planted.planted_law, "--examples", "3", *argv, "--out", str(out)]
    )
    summary = json.loads((out / "summary.json").read_text())
    statuses = {n: p["status"] for n, p in summary["properties"].items()}
    assert code == 3, (statuses, capsys.readouterr())
    assert set(statuses.values()) == {"harness defect"}, statuses
    assert summary["audit"]["verdict"] == "disagrees"
    found = summary["audit"]["defects"][0]
    assert reason in found["reason"] and found["scenario"]["law"] == planted.planted_law, found
    # Without the defect the same check decides: holds (0) or violated (1).
    again = ["check", "--law", law, "--examples", "3", *argv, "--out", str(tmp_path / "ok")]
    assert main(again) in (0, 1)


def test_a_crash_before_any_search_ends_leaves_a_crashed_summary(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    """A failure inside the first search, before any property's search ended, still leaves
    a summary, marked crashed, with the error (not only the folder's lock)."""

    def broken(*args: object, **kwargs: object) -> None:
        raise RuntimeError("a bug inside the first search")

    monkeypatch.setattr(verification.properties, "check_trace", broken)
    out = tmp_path / "early"
    assert main(["check", "--law", "sign-corrected", *FAST, "--out", str(out)]) == 3
    summary = json.loads((out / "summary.json").read_text())
    assert summary["state"] == "crashed" and "a bug inside the first search" in summary["crash"]
    assert summary["properties"]["barrier"]["status"] in ("interrupted", "not searched")
    assert "Traceback" in capsys.readouterr().err


@pytest.mark.slow
def test_a_signal_exits_130_with_a_summary_wherever_it_lands(tmp_path: Path) -> None:
    """SIGINT and SIGTERM at moments spread over a check's run (its start, its searches, its
    re-checks inside compiled calls): each ends it with exit 130 and an interrupted summary,
    never an internal error."""
    import signal
    import subprocess
    import sys
    import time

    argv = [sys.executable, "-m", "verification", "check", "--law", "paper", "--examples", "40"]
    delays = (1.2, 1.6, 2.0, 2.4, 2.9, 3.5)  # past the interpreter's start: its handler is set
    interrupted = 0
    for i, delay in enumerate(delays):
        out = tmp_path / f"run{i}"
        process = subprocess.Popen(
            [*argv, "--out", str(out)], stdout=subprocess.PIPE, stderr=subprocess.PIPE
        )
        time.sleep(delay)
        process.send_signal(signal.SIGINT if i % 2 else signal.SIGTERM)
        _, err = process.communicate(timeout=120)
        if process.returncode in (0, 1, 5):  # it finished before the signal
            continue
        assert process.returncode == 130, (delay, err.decode()[-2000:])
        summary = json.loads((out / "summary.json").read_text())
        assert summary["state"] == "interrupted", (delay, summary["state"])
        interrupted += 1
    assert interrupted >= len(delays) // 2, interrupted


def test_a_defect_acting_only_at_the_barrier_is_caught_in_ball_arithmetic(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """The field slowed to half within 1e-12 of the barrier, on the fast path alone: the
    printed law's real barrier violation is not excused (unresolved, exit 5) but found a
    harness defect (exit 3), by comparing the two implementations there in ball arithmetic;
    the summary says how many such states were compared."""
    from verification.fastpath import HARNESS_DEFECTS

    slow = next(d for d in HARNESS_DEFECTS if d.name == "near-barrier-slow")
    argv = ["check", "--examples", "3", "--properties", "barrier", "--no-shrink"]
    code = main([*argv, "--law", slow.planted_law, "--out", str(tmp_path / "slow")])
    summary = json.loads((tmp_path / "slow" / "summary.json").read_text())
    assert code == 3, (summary["properties"]["barrier"], capsys.readouterr().err[-2000:])
    assert summary["properties"]["barrier"]["status"] == "harness defect"
    audit = summary["audit"]
    assert audit["verdict"] == "disagrees" and audit["near_barrier_states"] > 0, audit
    # As written, the same check confirms the violation, and its near states agree.
    assert main([*argv, "--law", "paper", "--out", str(tmp_path / "as-written")]) == 1
    audit = json.loads((tmp_path / "as-written" / "summary.json").read_text())["audit"]
    assert audit["verdict"] == "agrees" and audit["near_barrier_states"] > 0, audit


@pytest.mark.parametrize(
    ("law", "design"),
    [
        ("mutant-coupling-saturated", "tv-asymmetric-blf"),
        ("sign-corrected", "mutant-steep-polynomial"),
        ("sign-corrected", "mutant-integrable-barrier"),
    ],
)
def test_a_bounded_barrier_force_that_crosses_is_violated_on_the_search_and_on_replay(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], law: str, design: str
) -> None:
    """The coupling saturated on the fast path, and designs whose slope is bounded or
    integrable (the same in controller/): the search finds the crossing, the re-check confirms
    it by the work the field can do over the remaining distance, exit 1; its replay says so
    again, exit 1."""
    out = tmp_path / law
    argv = ["check", "--law", law, "--design", design, "--properties", "barrier"]
    assert main([*argv, "--examples", "30", "--seed", "1", "--out", str(out)]) == 1
    entry = json.loads((out / "summary.json").read_text())["properties"]["barrier"]
    assert entry["status"] == "violated" and entry["outcome"] == "confirmed", entry
    record = json.loads((out / entry["json"]).read_text())
    assert record["kind"] == "reaches the barrier", record["what_happened"]
    capsys.readouterr()
    assert main(["replay", str(out / entry["json"])]) == 1
    assert "what happened: reaches the barrier" in capsys.readouterr().out


def test_a_summary_given_to_replay_is_named_as_one(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """``replay summary.json`` says what the file is and what to replay instead."""
    cell = next(p for p in sorted(CELLS.glob("*/summary.json")) if "violated" in p.read_text())
    assert main(["replay", str(cell)]) == 2
    err = capsys.readouterr().err
    assert "is a check's summary, not a counterexample" in err, err
    assert ".json beside it" in err, err


def test_pictures_of_a_folder_without_recordings_say_so(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """With the display tools installed (without them the command exits 4 naming them,
    whatever the folder holds: another test)."""
    from verification.recordings import missing_tools

    if missing_tools():
        pytest.skip(f"the display tools are missing: {missing_tools()}")
    assert main(["pictures", str(tmp_path)]) == 0
    assert "no recordings (.rrd) under" in capsys.readouterr().err


def test_claims_of_one_check_folder_read_its_own_summary(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """A check's own --out folder is accepted as well as the folder above it; a folder with no
    summary anywhere says what to give."""
    cell = sorted(CELLS.iterdir())[0]
    out = tmp_path / "claims.md"
    assert main(["claims", str(cell), "--out", str(out)]) == 0
    assert cell.name in out.read_text()
    assert main(["claims", str(tmp_path / "empty"), "--out", str(out)]) == 2
    assert "give a check's --out folder, or a folder of them" in capsys.readouterr().err


def test_each_progress_line_gives_the_margin_of_the_property_it_is_about(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """Margins of different properties are in different units: a line about the barrier's
    search gives the barrier's margin, never the least margin of another property."""
    argv = ["check", "--law", "sign-corrected", *FAST, "--out", str(tmp_path)]
    main([*argv, "--properties", "barrier,proof_steps"])
    lines = [line for line in capsys.readouterr().err.splitlines() if " examples (" in line]
    assert lines, "no progress line"
    for line in lines:
        phase = line.split(":")[0]
        about = phase.rpartition(" ")[2]
        if "smallest margin" in line:
            assert f"smallest margin of {about} so far:" in line, line


def test_a_check_under_a_torque_limit_says_so_in_its_summary_and_its_claims_column(
    tmp_path: Path,
) -> None:
    """The claims registry keeps a saturated search out of the theorem's columns only if the
    summary says the base was limited; one without a limit writes no such key."""
    from verification.search import Summary

    for name, extra in (("limited", ["--torque-limit", "5,2"]), ("ideal", [])):
        argv = ["check", "--law", "sign-corrected", *FAST, "--properties", "region"]
        assert main([*argv, *extra, "--out", str(tmp_path / name)]) in (0, 1, 5)
    limited = Summary.read(tmp_path / "limited" / "summary.json")
    assert limited.torque_limit == (5.0, 2.0)
    assert "torque_limit" not in json.loads((tmp_path / "ideal" / "summary.json").read_text())
    out = tmp_path / "claims.md"
    assert main(["claims", str(tmp_path), "--out", str(out)]) in (0, 1)
    assert "law `sign-corrected`, τmax 5,2 N·m" in out.read_text()
