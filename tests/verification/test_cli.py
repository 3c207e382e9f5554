"""The command line: listings, exit statuses, files, replay."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from verification.cli import main


def test_laws_and_scenarios_are_listed_name_first(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["laws"]) == 0
    laws = [line.split("\t")[0] for line in capsys.readouterr().out.splitlines()]
    assert laws[:2] == ["paper", "sign-corrected"] and "mutant-kv-sign" in laws
    assert main(["scenarios"]) == 0
    assert [line.split("\t")[0] for line in capsys.readouterr().out.splitlines()] == [
        "paper-static",
        "paper-dynamic",
    ]


def test_check_exit_statuses_and_summary(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    holds = tmp_path / "holds"
    args = [
        "check",
        "--law",
        "sign-corrected",
        "--examples",
        "5",
        "--properties",
        "barrier,constraint",
    ]
    assert main([*args, "--out", str(holds)]) == 0
    summary = json.loads((holds / "summary.json").read_text())
    assert summary["properties"]["barrier"]["status"] == "holds"
    assert summary["properties"]["barrier"]["examples"] >= 5

    broken = tmp_path / "broken"
    assert (
        main(
            [
                "check",
                "--law",
                "mutant-coupling-dropped",
                "--examples",
                "5",
                "--properties",
                "barrier",
                "--out",
                str(broken),
            ]
        )
        == 1
    )
    entry = json.loads((broken / "summary.json").read_text())["properties"]["barrier"]
    assert entry["status"] == "violated" and entry["confirmed"] is True
    assert Path(entry["recording"]).exists() and Path(entry["json"]).exists()
    assert entry["json"] in capsys.readouterr().out

    assert main(["replay", entry["json"]]) == 1
    assert "confirmed" in capsys.readouterr().out


def test_bad_usage_exits_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["check", "--properties", "nonsense", "--out", str(tmp_path)]) == 2
    assert "unknown properties ['nonsense']" in capsys.readouterr().err
    assert main(["check", "--examples", "0", "--out", str(tmp_path)]) == 2
    assert main(["check", "--horizon", "-1", "--out", str(tmp_path)]) == 2
    assert "horizon = -1.0" in capsys.readouterr().err
    assert main(["replay", str(tmp_path / "missing.json")]) == 2
    with pytest.raises(SystemExit) as exit_info:
        main(["check", "--law", "nope"])
    assert exit_info.value.code == 2
