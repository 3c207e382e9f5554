"""Fuzz the edges: malformed scenarios, files and arguments get exit 2 and one line, or run clean.

Never exit 1 without a confirmed violation, never a traceback for bad input (exit 3 is an
internal error, which a fuzzed input must not reach).
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from controller import ScenarioError, paper_static
from verification.cli import main
from verification.rechecks import scenario_from_json, scenario_to_json

FIELDS = list(scenario_to_json(paper_static()))

#: Values of every JSON kind, odd numbers included.
junk = st.recursive(
    st.none()
    | st.booleans()
    | st.integers(-5, 5)
    | st.floats(allow_nan=True, allow_infinity=True)
    | st.sampled_from([0.0, -0.0, 1e-300, 1e300, 0.2, -0.35])
    | st.text(max_size=5),
    lambda inner: (
        st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=8), inner, max_size=3)
    ),
    max_leaves=6,
)


@st.composite
def broken_descriptions(draw: st.DrawFn) -> object:
    """A valid scenario description with one part replaced, dropped or garbled, or junk."""
    base = scenario_to_json(paper_static())
    how = draw(st.sampled_from(["replace field", "replace leaf", "drop field", "junk"]))
    if how == "junk":
        return draw(junk)
    name = draw(st.sampled_from(FIELDS))
    if how == "drop field":
        base.pop(name)
    elif how == "replace field" or not isinstance(base[name], dict):
        base[name] = draw(junk)
    else:
        part = base[name]
        part[draw(st.sampled_from(sorted(part)))] = draw(junk)
    return base


@settings(max_examples=200, deadline=None, suppress_health_check=list(HealthCheck))
@given(broken_descriptions())
def test_a_broken_description_is_refused_with_a_value_error_or_builds(description: object) -> None:
    """A ValueError (ScenarioError is one) naming the problem, or a scenario; nothing else."""
    try:
        scenario = scenario_from_json(description)  # type: ignore[arg-type]
    except ScenarioError as error:
        assert error.assumption and str(error)
    except ValueError as error:
        assert "not a scenario description" in str(error)
    else:
        assert scenario.horizon > 0  # it built, so every check passed


OPTIONS = {
    "--scenario": st.sampled_from(["paper-static", "paper-dynamic", "nope", ""]),
    "--law": st.sampled_from(["paper", "sign-corrected", "mutant-kv-sign", "x", ""]),
    "--examples": st.sampled_from(["1", "0", "-3", "2.5", "x", ""]),
    "--seed": st.sampled_from(["0", "1", "-1", "x"]),
    "--horizon": st.sampled_from(["0.5", "0", "-1", "nan", "inf", "1e-15", "x"]),
    "--properties": st.sampled_from(["barrier", ",", "barrier,nope", " ", "region,constraint"]),
    "--rtol": st.sampled_from(["1e-8", "0", "1", "1e-20", "nan", "x"]),
    "--bogus": st.just("1"),
}
COMMANDS = ["check", "reproduce", "mutants", "replay", "claims", "laws", "scenarios", "nope"]


@st.composite
def argument_lists(draw: st.DrawFn) -> list[str]:
    command = draw(st.sampled_from(COMMANDS))
    argv = [command]  # valid checks are cut to one tiny search below, so the fuzz stays quick
    for option in draw(st.lists(st.sampled_from(sorted(OPTIONS)), max_size=3, unique=True)):
        argv += [option, draw(OPTIONS[option])]
    if draw(st.booleans()):
        argv.append(draw(st.sampled_from(["extra", "--", "-x"])))
    return argv


@settings(max_examples=60, deadline=None, suppress_health_check=list(HealthCheck))
@given(argv=argument_lists())
def test_fuzzed_arguments_exit_0_or_2_with_one_line(
    argv: list[str], tmp_path_factory: pytest.TempPathFactory, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path_factory.mktemp("fuzz")
    if argv[0] in ("check", "mutants"):
        argv = [*argv, "--out", str(out / "out")]
        if "--examples" not in argv:
            argv += ["--examples", "1"]
        if "--horizon" not in argv and argv[0] == "check":
            argv += ["--horizon", "0.2"]
        if "--properties" not in argv:
            argv += ["--properties", "barrier"]
        if argv[0] == "mutants":
            argv += ["--scenario", "paper-static"]
    elif argv[0] == "reproduce":
        # The runs, not the feasible-set maps (minutes; tests/verification/test_feasible.py).
        argv = [*argv, "--out", str(out / "report"), "--scenario", "paper-static"]
        argv += ["--feasible-grid", "0"]
    elif argv[0] == "replay":
        argv = [*argv, str(out / "missing.json")]
    elif argv[0] == "claims":
        argv = [*argv, str(out), "--out", str(out / "claims.md")]
    status = main(argv)
    captured = capsys.readouterr()
    assert status in (0, 1, 2, 4), (argv, status, captured.err)
    if status == 2:
        lines = captured.err.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("error:"), (argv, captured.err)
    if status == 1:
        summary = json.loads((out / "out" / "summary.json").read_text())
        confirmed = [e for e in summary["properties"].values() if e["status"] == "violated"]
        assert confirmed and all(e["confirmed"] for e in confirmed), (argv, summary)
    assert "Traceback" not in captured.err, (argv, captured.err)


@settings(max_examples=80, deadline=None, suppress_health_check=list(HealthCheck))
@given(
    record=st.one_of(
        junk, st.fixed_dictionaries({"property": junk, "scenario": broken_descriptions()})
    )
)
def test_fuzzed_replay_files_exit_2_with_one_line_or_replay(
    record: object, tmp_path_factory: pytest.TempPathFactory, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path_factory.mktemp("replay") / "record.json"
    path.write_text(json.dumps(record, allow_nan=True))
    status = main(["replay", str(path)])
    captured = capsys.readouterr()
    assert status in (0, 2), (record, status, captured.err)
    if status == 2:
        lines = captured.err.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("error:"), captured.err


def test_the_fuzz_reaches_both_outcomes(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """The fuzzed commands can both run cleanly and be refused: the fuzz is not vacuous."""
    ok = ["check", "--law", "sign-corrected", "--examples", "1", "--horizon", "0.2"]
    assert main([*ok, "--properties", "barrier", "--out", str(tmp_path / "a")]) == 0
    assert main(["check", "--horizon", "nan", "--out", str(tmp_path / "b")]) == 2
    assert capsys.readouterr().err.strip().splitlines()[-1].startswith("error:")
