"""The documentation's reference pages, generated from the registries they describe.

Every page here is rebuilt from the code at each build (``nox -s docs`` runs
:func:`on_pre_build` as an MkDocs hook), so a reference page cannot fall behind what it
documents, and none is kept in git. ``tests/test_docs.py`` checks that every command, exit
status, property, status, claim, law, design and scenario reaches its page.
"""

from __future__ import annotations

import inspect
import json
import os
from pathlib import Path
from typing import Any

#: Where the generated pages go, under the documentation's folder (ignored by git).
FOLDER = "reference"


def _table(header: tuple[str, ...], rows: list[tuple[str, ...]]) -> str:
    def cell(text: str) -> str:
        return str(text).replace("|", "\\|").replace("\n", " ")

    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(cell(c) for c in row) + " |" for row in rows]
    return "\n".join(lines) + "\n"


def _help(argv: list[str]) -> str:
    """What ``python -m verification ARGV --help`` prints."""
    import contextlib
    import io

    from verification.cli import main

    printed = io.StringIO()
    with contextlib.redirect_stdout(printed), contextlib.suppress(SystemExit):
        main([*argv, "--help"])
    return printed.getvalue()


def commands() -> str:
    """Every command's ``--help``, as argparse prints it at 80 columns."""
    os.environ["COLUMNS"] = "80"  # argparse wraps at the terminal's width
    from verification.cli import COMMANDS

    parts = ["# Commands\n", "`python -m verification --help`:\n"]
    parts.append("```text\n" + _help([]) + "```\n")
    for command in COMMANDS:
        parts.append(f"## {command.name}\n\n{command.help}.\n")
        parts.append("```text\n" + _help([command.name]) + "```\n")
    return "\n".join(parts)


def exit_codes() -> str:
    """The exit-status contract of every command."""
    from verification.catalog import EXIT_CODES

    rows = [(str(code), meaning) for code, meaning in EXIT_CODES.items()]
    return "# Exit statuses\n\n" + _table(("status", "meaning"), rows)


def properties() -> str:
    """The properties a check judges, and the statuses a property can end with."""
    from verification.catalog import CATALOG, OUTCOMES, STATUSES

    rows = [(p.name, p.claim, p.kind, p.unit, "yes" if p.instant else "") for p in CATALOG]
    text = "# Properties and statuses\n\n## Properties\n\n"
    text += _table(("name", "claim", "kind", "margin unit", "at every instant"), rows)
    text += "\n## Statuses of a property\n\n"
    text += _table(("status", "meaning"), list(STATUSES.items()))
    text += "\n## Outcomes of a re-check\n\n"
    text += _table(("outcome", "meaning"), list(OUTCOMES.items()))
    return text


def claims() -> str:
    """The paper's claims as the registry holds them, and the statuses a claim can have."""
    from verification.claims import CLAIM_STATUSES, PAPER_CLAIMS, PROOF_CHECKS

    rows = []
    for claim in PAPER_CLAIMS:
        source = ", ".join(str(v) for v in vars(claim.source).values() if v)
        rows.append((claim.id, source, claim.statement, ", ".join(claim.checks)))
    text = "# The paper's claims\n\n"
    text += _table(("id", "source", "statement", "checks"), rows)
    text += "\n## Statuses of a claim\n\n"
    text += _table(("status", "meaning"), list(CLAIM_STATUSES.items()))
    text += "\n## Proofs a claim may name\n\n"
    text += "How each is done: [Proofs](../explanation/proofs.md).\n\n"
    text += _table(("check", "what it proves"), list(PROOF_CHECKS.items()))
    return text


def scenario_space() -> str:
    """The scenario space and the sampled states, as data: every range and probability."""
    from verification.scenarios import DISTRIBUTION, STATE_DISTRIBUTION

    def block(data: Any) -> str:
        return "```json\n" + json.dumps(data, indent=2, default=str) + "\n```\n"

    return (
        "# The scenario space\n\nWhat the searches vary around a base scenario and what the "
        "i.i.d. phase draws, with its probabilities.\n\n## Scenarios\n\n"
        + block(DISTRIBUTION)
        + "\n## Sampled states of the state properties\n\n"
        + block(STATE_DISTRIBUTION)
    )


def registries() -> str:
    """The laws, designs and base scenarios a check can name, installed plug-ins included."""
    from controller import SCENARIOS, laws
    from controller.designs import designs

    text = "# Laws, designs and scenarios\n\n## Laws (`--law`)\n\n"
    text += _table(("name", "what it is"), [(n, law.summary) for n, law in laws().items()])
    text += "\n## Designs (`--design`)\n\n"
    text += _table(("name", "what it is"), [(n, d.summary) for n, d in designs().items()])
    text += "\n## Base scenarios (`--scenario`)\n\n"
    rows = [(name, base.summary) for name, base in SCENARIOS.items()]
    text += _table(("name", "what it is"), rows)
    return text


#: The files the harness writes and reads: the object whose docstring describes each, and a
#: committed example of it (from the repository's root), if one is committed.
FORMATS = {
    "summary.json": ("verification.search._results", "reports/campaign/cells/*/summary.json"),
    "counterexample JSON": ("verification.rechecks._replay", "tests/corpus/*.json"),
    "claims.json": ("verification.claims._registry", None),
    "campaign.json": ("verification.campaign", "reports/campaign/campaign.json"),
    "requirements TOML": ("verification.properties.stl.load_file", None),
}

#: The repository's root, where the committed examples are.
ROOT = Path(__file__).resolve().parents[1]


def _described(dotted: str) -> str:
    """The docstring of a module, or of a module's function (``module.function``)."""
    import importlib

    try:
        return inspect.getdoc(importlib.import_module(dotted)) or ""
    except ModuleNotFoundError:
        module, _, name = dotted.rpartition(".")
        return inspect.getdoc(getattr(importlib.import_module(module), name)) or ""


def _shape(value: Any, depth: int = 0) -> Any:
    """A JSON value's outline: its keys, each with its first item, numbers and strings kept."""
    if isinstance(value, dict):
        if depth >= 3:
            return "{...}"
        return {key: _shape(item, depth + 1) for key, item in value.items()}
    if isinstance(value, list):
        return [_shape(value[0], depth + 1), "..."] if len(value) > 1 else value
    if isinstance(value, str) and len(value) > 60:
        return value[:57] + "..."
    return value


def file_formats() -> str:
    """Each file format, in the words of the code that writes it, with a committed example."""
    text = "# File formats\n"
    for name, (dotted, example) in FORMATS.items():
        text += f"\n## {name}\n\nFrom `{dotted}`:\n\n" + _quoted(_described(dotted)) + "\n"
        found = sorted(ROOT.glob(example)) if example else []
        if found:
            shape = _shape(json.loads(found[0].read_text()))
            where = found[0].relative_to(ROOT).as_posix()
            text += f"An outline of `{where}` (first item of each list):\n\n"
            text += "```json\n" + json.dumps(shape, indent=2, allow_nan=True) + "\n```\n"
    return text


def _quoted(doc: str) -> str:
    """A docstring as markdown: its reStructuredText literal blocks as code blocks."""
    out: list[str] = []
    literal = False
    for line in doc.splitlines():
        if literal and line and not line.startswith(" "):
            out.append("```")
            literal = False
        if line.endswith("::"):
            out.append(line[:-1])
            out.append("```text")
            literal = True
            continue
        out.append(line.removeprefix("    ") if literal else line.replace("``", "`"))
    if literal:
        out.append("```")
    return "\n".join(out) + "\n"


PAGES = {
    "commands.md": commands,
    "exit-codes.md": exit_codes,
    "properties.md": properties,
    "claims.md": claims,
    "scenario-space.md": scenario_space,
    "registries.md": registries,
    "file-formats.md": file_formats,
}


def write(docs: Path) -> list[Path]:
    """Write every reference page under ``docs/reference``; the paths written."""
    folder = docs / FOLDER
    folder.mkdir(parents=True, exist_ok=True)
    written = []
    for name, page in PAGES.items():
        path = folder / name
        text = page()
        if not path.exists() or path.read_text() != text:  # unchanged pages keep their time
            path.write_text(text)
        written.append(path)
    return written


def on_pre_build(config: Any) -> None:
    """The MkDocs hook: the reference pages, regenerated before every build."""
    write(Path(config["docs_dir"]))
