"""The documentation: its reference pages are generated from the registries they describe, and
every page is in the site's navigation.

The pages are rebuilt at every build (``docs/reference.py``, an MkDocs hook that ``nox -s
docs`` runs in strict mode); these tests check that what the generator writes reaches every
entry of every registry, so that a new command, property, status or claim cannot be missing
from its page.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path
from types import ModuleType

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def reference() -> ModuleType:
    spec = importlib.util.spec_from_file_location("docs_reference", ROOT / "docs/reference.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def pages(reference: ModuleType, tmp_path_factory: pytest.TempPathFactory) -> dict[str, str]:
    written = reference.write(tmp_path_factory.mktemp("docs"))
    return {path.name: path.read_text() for path in written}


def test_every_command_and_its_help_is_on_the_commands_page(pages: dict[str, str]) -> None:
    import contextlib
    import io

    from verification.cli import COMMANDS, main

    for command in COMMANDS:
        printed = io.StringIO()
        with contextlib.redirect_stdout(printed), contextlib.suppress(SystemExit):
            main([command.name, "--help"])
        assert f"## {command.name}\n" in pages["commands.md"]
        # The usage line names every option of the command.
        assert printed.getvalue().splitlines()[0] in pages["commands.md"], command.name


def test_every_exit_status_property_status_and_outcome_has_its_row(pages: dict[str, str]) -> None:
    from verification.catalog import CATALOG, EXIT_CODES, OUTCOMES, STATUSES

    for code in EXIT_CODES:
        assert f"| {code} |" in pages["exit-codes.md"], code
    for prop in CATALOG:
        assert f"| {prop.name} |" in pages["properties.md"], prop.name
    for status in (*STATUSES, *OUTCOMES):
        assert f"| {status} |" in pages["properties.md"], status


def test_every_claim_of_the_paper_and_every_claim_status_has_its_row(
    pages: dict[str, str],
) -> None:
    from verification.claims import CLAIM_STATUSES, PAPER_CLAIMS, PROOF_CHECKS

    for claim in PAPER_CLAIMS:
        assert f"| {claim.id} |" in pages["claims.md"], claim.id
    for check in PROOF_CHECKS:
        assert f"| {check} |" in pages["claims.md"], check
    for status in CLAIM_STATUSES:
        assert f"| {status} |" in pages["claims.md"], status


def test_every_law_design_scenario_and_range_is_listed(pages: dict[str, str]) -> None:
    from controller import SCENARIOS, laws
    from controller.designs import designs
    from verification.scenarios import DISTRIBUTION

    for name in (*laws(), *designs(), *SCENARIOS):
        assert f"| {name} |" in pages["registries.md"], name
    for part in DISTRIBUTION:
        assert f'"{part}"' in pages["scenario-space.md"], part


def test_every_file_format_is_described(pages: dict[str, str], reference: ModuleType) -> None:
    for name in reference.FORMATS:
        section = pages["file-formats.md"].split(f"## {name}\n", 1)
        assert len(section) == 2, name
        assert len(section[1].split("\n## ", 1)[0].strip()) > 200, name


def test_the_navigation_holds_every_page_and_every_page_exists(reference: ModuleType) -> None:
    import re

    config = (ROOT / "mkdocs.yml").read_text()
    listed = set(re.findall(r":\s*([\w/-]+\.md)\s*$", config, re.M))
    written = {f"{reference.FOLDER}/{name}" for name in reference.PAGES}
    kept = {
        p.relative_to(ROOT / "docs").as_posix()
        for p in (ROOT / "docs").rglob("*.md")
        if not p.relative_to(ROOT / "docs").as_posix().startswith(reference.FOLDER + "/")
    }
    assert listed == kept | written
