"""Report: the paper's Figures 1-6 regenerated from traces, and a README that shows them.

Files are written to a temporary folder beside the output and moved into place only once all of
them exist, so an interrupted run leaves nothing half-written.
"""

from __future__ import annotations

import json
import math
import os
import shutil
import tempfile
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Ellipse, Rectangle

from controller import BreathingBox, EllipseConstraint, StaticBox
from controller.designs import DEFAULT as DEFAULT_DESIGN
from verification.catalog import CLAIMS, PROPERTIES
from verification.claims import (
    ANY_LAW,
    CLAIM_STATUSES,
    JUDGED_LAWS,
    NUMERICAL_CHECKS,
    PAPER_CLAIMS,
    Evidence,
    GalleryItem,
    Registry,
    Search,
    Source,
    TorqueLimit,
    build_registry,
    column_label,
    gallery,
    limit_text,
    read_searches,
    relative,
    requirement_claims,
    worst,
)
from verification.files import write_atomic
from verification.iid import describe
from verification.search import PAPER_DESIGN
from verification.simulation import Trace

#: The hand-written errata, relative to the reports folder: apart from the generated files.
ERRATA = "errata/ERRATA.md"


def _path(trace: Trace) -> Figure:
    fig, ax = plt.subplots(figsize=(5.2, 5.4))
    constraint = trace.scenario.constraint
    if isinstance(constraint, StaticBox | BreathingBox):
        c = constraint.bound()
        ax.add_patch(
            Rectangle(
                (-c[0], -c[1]), 2 * c[0], 2 * c[1], fill=False, color="k", lw=1.2, label="region"
            )
        )
    if isinstance(constraint, EllipseConstraint):
        a = constraint.semi_axes
        ax.add_patch(
            Ellipse((0, 0), 2 * a[0], 2 * a[1], fill=False, color="k", lw=1.2, label="ellipse (41)")
        )
        kc = trace.kc[0]
        ax.add_patch(
            Rectangle(
                (-kc[0], -kc[1]),
                2 * kc[0],
                2 * kc[1],
                fill=False,
                color="0.5",
                ls="--",
                lw=0.8,
                label="limits $|x_i| < k_{ci}(0)$",
            )
        )
    ax.plot(trace.xd[:, 0], trace.xd[:, 1], color="tab:red", lw=1.2, label="desired $x_d$")
    ax.plot(trace.x[:, 0], trace.x[:, 1], color="tab:blue", lw=1.0, label="end-effector $x$")
    ax.plot(*trace.x[0], "o", color="tab:blue", ms=4)
    ax.set_aspect("equal")
    ax.set_xlabel("$x_1$ [m]")
    ax.set_ylabel("$x_2$ [m]")
    # Below the axes: inside, the legend would cover the path near the region's edge.
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=2, fontsize=8)
    ax.set_title("End-effector path in the constrained region")
    fig.tight_layout()
    return fig


def _legend_below(fig: Figure) -> Figure:
    """``fig`` with one legend of its lines below the plots, where it covers no data.

    Lines of one label in several plots (the axes of ``x_i``) are listed once.
    """
    entries: dict[str, Any] = {}
    for ax in fig.axes:
        for handle, label in zip(*ax.get_legend_handles_labels(), strict=True):
            entries.setdefault(label, handle)
    fig.legend(
        list(entries.values()),
        list(entries),
        loc="lower center",
        ncol=min(len(entries), 4),
        fontsize=8,
    )
    fig.tight_layout(rect=(0.0, 0.08, 1.0, 1.0))
    return fig


def _position(trace: Trace) -> Figure:
    fig, axes = plt.subplots(2, 1, figsize=(6.4, 4.8), sharex=True)
    for i, ax in enumerate(axes):
        ax.plot(trace.t, trace.x[:, i], color="tab:blue", lw=1.0, label="$x_i$")
        ax.plot(trace.t, trace.xd[:, i], color="tab:red", lw=0.8, ls="--", label="$x_{di}$")
        ax.plot(trace.t, trace.kc[:, i], color="k", lw=0.8, label="$\\pm k_{ci}$")
        ax.plot(trace.t, -trace.kc[:, i], color="k", lw=0.8)
        ax.set_ylabel(f"$x_{i + 1}$ [m]")
    axes[-1].set_xlabel("t [s]")
    axes[0].set_title("End-effector position against the limits")
    return _legend_below(fig)


def _error(trace: Trace) -> Figure:
    fig, axes = plt.subplots(2, 1, figsize=(6.4, 4.8), sharex=True)
    for i, ax in enumerate(axes):
        ax.plot(trace.t, trace.z[:, i], color="tab:blue", lw=1.0, label="$z_i$")
        ax.plot(trace.t, trace.kb[:, i], color="tab:green", lw=0.8, label="$k_{bi}$")
        ax.plot(trace.t, -trace.ka[:, i], color="tab:orange", lw=0.8, label="$-k_{ai}$")
        ax.set_ylabel(f"$z_{i + 1}$ [m]")
    axes[-1].set_xlabel("t [s]")
    axes[0].set_title(f"Tracking error between the limits of {trace.scenario.design}")
    return _legend_below(fig)


def _estimates_torque(trace: Trace) -> Figure:
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(6.4, 4.8), sharex=True)
    theta = trace.scenario.robot.theta
    for i, color in enumerate(("tab:blue", "tab:red")):
        top.plot(
            trace.t, trace.theta_hat[:, i], color=color, lw=1.0, label=f"$\\hat\\theta_{i + 1}$"
        )
        top.axhline(theta[i], color=color, lw=0.6, ls=":", label=f"$\\theta_{i + 1}$ (true)")
        bottom.plot(trace.t, trace.tau[:, i], color=color, lw=0.8, label=f"$\\tau_{i + 1}$ [N m]")
    top.set_ylabel("estimate [kg]")
    bottom.set_ylabel("torque [N m]")
    bottom.set_xlabel("t [s]")
    top.set_title("Parameter estimates and input torque")
    return _legend_below(fig)


PLOTS: dict[str, tuple[Callable[[Trace], Figure], str]] = {
    "path": (_path, "end-effector path with the region and the reference"),
    "position": (_position, "x(t) against the limits ±kc(t)"),
    "error": (_error, "z(t) between -ka(t) and kb(t)"),
    "estimates-torque": (_estimates_torque, "θ̂(t) against the true masses, and τ(t)"),
}

#: The paper's figure each plot reproduces, by scenario name.
PAPER_FIGURES = {
    ("paper-static", "path"): "Fig. 1",
    ("paper-static", "position"): "Fig. 2",
    ("paper-static", "error"): "Fig. 3",
    ("paper-static", "estimates-torque"): "Fig. 4",
    ("paper-dynamic", "path"): "Fig. 5",
    ("paper-dynamic", "error"): "Fig. 6",
}


def _law(trace: Trace) -> str:
    """The law, and the design when it is not the paper's."""
    scenario = trace.scenario
    if scenario.design == DEFAULT_DESIGN:
        return scenario.law
    return f"{scenario.law}, {scenario.design}"


def _summary_row(name: str, trace: Trace) -> str:
    limit_margin = np.min(trace.kc - np.abs(trace.x))
    tail = trace.t >= trace.t[-1] - 2 * np.pi / max(trace.scenario.reference.max_rate(), 1e-9)
    return (
        f"| {name} | {_law(trace)} | {trace.status} | {abs(trace.xi[0]).max():.4f} | "
        f"{np.max(np.abs(trace.xi[tail])):.4f} | "
        f"{limit_margin * 1e3:.3f} | {np.max(np.abs(trace.z[tail])) * 1e3:.3f} | "
        f"{trace.V2[0]:.4f} → {trace.V2[-1]:.4f} | {np.max(np.abs(trace.tau)):.3f} | "
        f"{trace.accepted} / {trace.rejected} |"
    )


def _feasible_section(out: Path) -> list[str]:
    """The headline claim's table and maps from ``out/feasible-set.json``, if it is there."""
    path = out / "feasible-set.json"
    if not path.is_file():
        return []
    document = json.loads(path.read_text(encoding="utf-8"))
    lines = [
        "",
        "## The headline claim: feasible initial positions",
        "",
        f"From [feasible-set.json](feasible-set.json): {document['description']}.",
        "",
        "| scenario | design | guaranteed [cm²] | observed [cm²] | ratio to constant-barrier "
        "(guaranteed / observed) |",
        "|---|---|---|---|---|",
    ]
    for scenario, designs in document["scenarios"].items():
        for design, entry in designs.items():
            ratios = [
                f"{entry[key]:.3g}" if entry.get(key) is not None else "-"
                for key in (
                    "guaranteed_ratio_to_constant_barrier",
                    "observed_ratio_to_constant_barrier",
                )
            ]
            lines.append(
                f"| {scenario} | {design} | {entry['guaranteed_area'] * 1e4:.3g} | "
                f"{entry['observed_area'] * 1e4:.3g} ± {entry['observed_uncertainty'] * 1e4:.2g}"
                f" | {' / '.join(ratios)} |"
            )
    for scenario in document["scenarios"]:
        picture = f"feasible-{scenario}.png"
        if (out / picture).is_file():
            lines += ["", f"![feasible initial positions, {scenario}]({picture})"]
    return lines


def _torque_section(out: Path) -> list[str]:
    """The headline under torque limits and the torque each start needs, from
    ``out/feasible-torque.json`` and ``out/torque-need.json``, where they are there."""
    series, need = out / "feasible-torque.json", out / "torque-need.json"
    lines: list[str] = []
    if series.is_file():
        document = json.loads(series.read_text(encoding="utf-8"))
        designs = list(
            dict.fromkeys(d for e in document["scenarios"].values() for d in e["limits"]["none"])
        )
        lines += [
            "",
            "## The headline under torque limits",
            "",
            "Written by `python -m verification feasible --torque-limits --out "
            f"{out.as_posix()}`: {document['description']}. Theorem 1 assumes an ideal actuator: "
            "under a limit these are observations, not guarantees.",
            "",
            "| scenario | tau_max [N m] | "
            + " | ".join(f"{d} observed [cm²]" for d in designs)
            + " | paper's design against constant-barrier |",
            "|---|---|" + "---|" * len(designs) + "---|",
        ]
        for scenario, entry in document["scenarios"].items():
            limits = entry["limits"]
            for key in sorted(limits, key=lambda k: math.inf if k == "none" else float(k)):
                areas = [
                    f"{limits[key][d]['observed_area'] * 1e4:.3g} ± "
                    f"{limits[key][d]['observed_uncertainty'] * 1e4:.2g}"
                    if d in limits[key]
                    else "-"
                    for d in designs
                ]
                beats = entry["beats_constant_barrier"].get(key, "-")
                lines.append(f"| {scenario} | {key} | {' | '.join(areas)} | {beats} |")
        for scenario, entry in document["scenarios"].items():
            below, start = (
                entry["largest_limit_it_does_not_beat_it"],
                entry["beats_it_at_every_limit_from"],
            )
            if below is None:
                said = "at every limit of the series"
            elif start is None:
                said = f"not at the series' largest limit, {below:g} N m"
            else:
                said = f"at every limit from {start:g} N m on, not at {below:g} N m"
            lines += [
                "",
                f"{scenario}: the paper's design observes more feasible starts than the "
                f"constant barrier {said}.",
            ]
        if (out / "feasible-torque.png").is_file():
            lines += ["", "![feasible starts against the torque limit](feasible-torque.png)"]
    if need.is_file():
        document = json.loads(need.read_text(encoding="utf-8"))
        lines += [
            "",
            "## The torque each feasible start needs",
            "",
            f"From [torque-need.json](torque-need.json): {document['description']}.",
            "",
            "| scenario | design | starts kept | median peak [N m] | largest peak [N m] |",
            "|---|---|---|---|---|",
        ]
        for scenario, designs in document["scenarios"].items():
            for design, entry in designs.items():
                median, largest = entry["median_peak"], entry["largest_peak"]
                lines.append(
                    f"| {scenario} | {design} | {entry['kept']} of {entry['starts']} | "
                    + (f"{median:.3g} | {largest:.3g} |" if largest is not None else "- | - |")
                )
        for scenario in document["scenarios"]:
            picture = f"torque-need-{scenario}.png"
            if (out / picture).is_file():
                lines += ["", f"![the torque each start needs, {scenario}]({picture})"]
    return lines


def write_report(traces: dict[str, Trace], out: Path, command: str) -> list[Path]:
    """Write the figures of every trace and a ``README.md`` into ``out``.

    Parameters
    ----------
    traces
        Traces by scenario name (e.g. ``paper-static``).
    out
        Output folder, created if missing; files of the same names are replaced.
    command
        The command that regenerates the report, quoted in the README.

    Returns
    -------
    list of Path
        The files written.
    """
    out.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=".report-", dir=out))
    try:
        names: list[str] = []
        lines = [
            "# Reproduction of the paper's simulations",
            "",
            f"Regenerated by `{command}`. Every figure is drawn from every accepted step of the "
            "fast path (Dormand-Prince 5(4)), "
            f"rtol = {next(iter(traces.values())).rtol:g}.",
            "",
            "| scenario | law | status | max abs ξ(0) | max abs ξ, last period "
            "| min (kc − abs x) [mm] "
            "| max abs z, last period [mm] | V2(0) → V2(end) | max abs τ [N m] "
            "| steps accepted / rejected |",
            "|---|---|---|---|---|---|---|---|---|---|",
        ]
        lines += [_summary_row(name, trace) for name, trace in traces.items()]
        if (out / "claims.md").exists():
            lines += [
                "",
                "What the property searches found is in [claims.md](claims.md)"
                + (f" and [ERRATA.md]({ERRATA})." if (out / ERRATA).exists() else "."),
            ]
        lines += _feasible_section(out)
        lines += _torque_section(out)
        for name, trace in traces.items():
            lines += ["", f"## {name}", ""]
            for plot, (draw, caption) in PLOTS.items():
                fig = draw(trace)
                file = f"{name}-{plot}.png"
                if not fig.legends:  # a figure's own legend below the plots has its layout
                    fig.tight_layout()
                fig.savefig(staging / file, dpi=110)
                plt.close(fig)
                names.append(file)
                paper = PAPER_FIGURES.get((name, plot))
                label = f"{caption} ({paper} of the paper)" if paper else caption
                lines += [f"![{label}]({file})", "", f"*{label}*", ""]
        (staging / "README.md").write_text("\n".join(lines).rstrip() + "\n", encoding="utf-8")
        names.append("README.md")
        for file in names:
            os.replace(staging / file, out / file)
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    return [out / file for file in names]


def _link(folder: Path, named: str, out: Path) -> str:
    """The path of ``named`` (relative to its summary's folder) as seen from ``out``'s folder."""
    target = folder / named
    if not target.exists() and Path(named).exists():
        target = Path(named)  # summaries written before paths were relative to their folder
    return relative(target, out.parent)


def _evidence_text(evidence: Evidence) -> str:
    design = "" if evidence.design == PAPER_DESIGN else f", design `{evidence.design}`"
    where = f"{evidence.check} on {evidence.scenario}{design}"
    text = f"{where}: {evidence.status}" + ("" if evidence.counts else " (does not count)")
    text += f" (i.i.d. {describe(evidence.iid)})" if isinstance(evidence.iid, dict) else ""
    if evidence.counterexample:
        text += f", [counterexample]({evidence.counterexample})"
    elif evidence.summary:
        text += f", [summary]({evidence.summary})"
    if evidence.check not in PROPERTIES and evidence.detail:  # not a search: say what it found
        text += f" ({evidence.detail})"
    return text


def _limited(limit: TorqueLimit) -> str:
    """``, τmax 5 N·m`` under a torque limit, else nothing."""
    return "" if limit is None else f", τmax {limit_text(limit)} N·m"


def _where(source: Source) -> str:
    """The shortest place a claim is made: its figure, else its equation, else its section."""
    return source.figure or source.equation or source.section


def _glance(registry: Registry) -> list[str]:
    """The one-screen matrix: one row per claim, one status word and figure per law (and per
    law under each torque limit a search had)."""
    groups: list[tuple[str, TorqueLimit]] = [(law, None) for law in JUDGED_LAWS]
    groups += [(law, v) for v in registry.limits for law in JUDGED_LAWS]
    columns = " | ".join(
        f"law `{law}`" + ("" if v is None else f", τmax {limit_text(v)} N·m") for law, v in groups
    )
    under_limits = (
        [
            "",
            "The columns with τmax are the same searches with actuators that deliver at most "
            "that torque per joint (the law computes its torque, the plant receives it cut to the "
            "limit). Theorem 1 assumes no limit, so these columns say what is observed with real "
            "actuators, not what the paper claims; a claim about the plant alone or about the "
            "ideal actuator's guarantee (the headline) has no such column (–).",
        ]
        if registry.limits
        else []
    )
    lines = [
        "## At a glance",
        "",
        "The paper's design (`tv-asymmetric-blf`), each claim under the law the paper prints, "
        "(28) `paper`, and under the corrected law. Beside `holds`: the weakest Clopper-Pearson "
        "95 % bound on the violation probability of the i.i.d. draws that bear on it (with the "
        "share judged where not all were), or what a deterministic claim rests on; beside "
        "`proved` (a proof on its stated region): the same of the sampled checks beside it; beside "
        "`violated`: the most i.i.d. draws any of its searches saw violate it. "
        "[Details](#claims-in-detail) per claim below; the data in [claims.json](claims.json).",
        *under_limits,
        "",
        f"| claim | where | {columns} |",
        "|---|---|" + "---|" * len(groups),
    ]
    for status in registry.claims:
        claim = status.claim
        cells = []
        for law, limit in groups:
            if not claim.space.laws and limit is not None:
                cells.append("–")
                continue
            column = column_label(law, limit) if claim.space.laws else ANY_LAW
            cell = status.cells.get(column)
            if cell is None:
                cells.append("not claimed")
                continue
            figure = cell.figure
            cells.append(f"**{cell.status}**" + (f" {figure}" if figure else ""))
        row = [f"[{claim.id}](#{claim.id})", _where(claim.source), *cells]
        lines.append("| " + " | ".join(c.replace("|", "\\|") for c in row) + " |")
    return lines


def _designs(searches: list[Search]) -> list[str]:
    """Each searched property per design and law, the worst status over the base scenarios."""
    designs = sorted({s.design for s in searches}, key=lambda d: (d != PAPER_DESIGN, d))
    laws = [law for law in JUDGED_LAWS if any(s.law == law for s in searches)]
    laws += sorted({s.law for s in searches} - set(laws))
    limits: list[TorqueLimit] = [None]
    limits += sorted({s.torque_limit for s in searches if s.torque_limit is not None})
    pairs = [(d, law, v) for v in limits for d in designs for law in laws if any(
        s.design == d and s.law == law and s.torque_limit == v for s in searches
    )]  # fmt: skip
    checked = {name for s in searches for name in s.summary.properties}
    names = [n for n in CLAIMS if n in checked] + sorted(checked - set(CLAIMS))
    lines = [
        "## Designs compared",
        "",
        "Each property the searches check, per design and law: the worst status over the base "
        "scenarios searched (figures and counterexamples in [Searches](#searches)).",
        "",
        "| property | " + " | ".join(f"`{d}`, `{law}`{_limited(v)}" for d, law, v in pairs) + " |",
        "|---|" + "---|" * len(pairs),
    ]
    for name in names:
        cells = []
        for design, law, limit in pairs:
            found = [
                s.summary.properties[name].status
                for s in searches
                if s.design == design
                and s.law == law
                and s.torque_limit == limit
                and name in s.summary.properties
            ]
            cells.append(worst(found) if found else "not checked")
        lines.append(f"| `{name}` | " + " | ".join(cells) + " |")
    return lines


def _details(registry: Registry) -> list[str]:
    """Per claim: where, what, which checks on which scenarios, and each column's evidence."""
    lines = [
        "## Claims in detail",
        "",
        "Every claim of the paper with the checks that test it and its status under each "
        "adaptation law, derived from the evidence "
        f"({', '.join(f'`{s}`' for s in CLAIM_STATUSES)}). "
        "A claim about the paper's design is judged under the law the paper prints, (28) "
        f"`paper`; claims that do not depend on the law have one status ({ANY_LAW}). `run:` "
        "checks are the base scenario's own run (what a figure shows); property names are the "
        "searches. Under each `holds` stands what it rests on: where i.i.d. draws bear on the "
        "claim, the weakest Clopper-Pearson 95 % upper bound on the violation probability among "
        "them (`k of n; p ≤ bound`, about the stated distribution: `iid.DISTRIBUTION`, "
        "`iid.STATE_DISTRIBUTION`, or uniform states of the region for Properties 1-3); a claim "
        "about the paper's own runs (its figures) is deterministic, checked on those runs under "
        "two integrators.",
    ]
    for status in registry.claims:
        claim = status.claim
        lines += [
            "",
            f"### {claim.id}",
            "",
            f"{claim.source}: {claim.statement}. Checks {', '.join(f'`{c}`' for c in claim.checks)}"
            f" on {claim.space}.",
            "",
        ]
        for column, cell in status.cells.items():
            limit = cell.evidence[0].torque_limit if cell.evidence else None
            law = cell.evidence[0].law if limit is not None else column
            heading = f"law `{law}`{_limited(limit)}" if claim.space.laws else column
            confidence = f": {cell.confidence}" if cell.confidence else ""
            lines.append(f"- {heading}: **{cell.status}**{confidence}")
            lines += [f"  - {_evidence_text(e)}" for e in cell.evidence]
    lines += ["", "Numerical checks:", ""]
    lines += [f"- `{name}`: {what}" for name, what in NUMERICAL_CHECKS.items()]
    return lines


def _gallery_table(items: list[GalleryItem]) -> list[str]:
    lines = [
        "## Counterexamples",
        "",
        "Every counterexample a summary refers to, with its picture where one was rendered. "
        "Git holds the JSON: `python -m verification replay FILE.json` rebuilds a recording, "
        "`python -m verification pictures FOLDER` the pictures of a folder's recordings.",
        "",
    ]
    if not items:
        return [*lines, "No summary refers to a counterexample."]
    lines += [
        "| picture | search | property | outcome | kind | what happened | t [s] |",
        "|---|---|---|---|---|---|---|",
    ]
    for item in items:
        picture = f"![{item.property}]({item.picture})" if item.picture else "no picture"
        when = f"{item.time:.4g}" if item.time is not None else "-"
        outcome = item.outcome
        if item.certificate is not None:
            certificate = item.certificate
            outcome += (
                f", certified at t = {certificate['time']:.4g} s"
                if certificate["outcome"] == "certified"
                else f", not certified: {certificate['reason']}"
            )
        row = [
            picture,
            f"{item.scenario}, law `{item.law}`",
            f"[`{item.property}`]({item.json})",
            outcome,
            item.kind or "-",
            item.what_happened or "-",
            when,
        ]
        lines.append("| " + " | ".join(cell.replace("|", "\\|") for cell in row) + " |")
    return lines


def _search_table(searches: list[Search], out: Path) -> list[str]:
    """The per-search table: one row per property, one column per search.

    A column names its search's (scenario, law, design), and its seed when the seeds differ.
    """
    checked = {name for s in searches for name in s.summary.properties}
    names = [n for n in CLAIMS if n in checked] + sorted(checked - set(CLAIMS))
    columns = [
        f"{s.scenario}, law `{s.law}`"
        + ("" if s.design == PAPER_DESIGN else f", design `{s.design}`")
        + _limited(s.torque_limit)
        + (f", seed {s.summary.seed}" if len({t.summary.seed for t in searches}) > 1 else "")
        + ("" if s.summary.finished else f" ({s.summary.state})")
        for s in searches
    ]
    lines = [
        "## Searches",
        "",
        "| property | claim | " + " | ".join(columns) + " |",
        "|---|---|" + "---|" * len(columns),
    ]
    for name in names:
        cells = []
        for search in searches:
            entry = search.summary.properties.get(name)
            if entry is None:
                cells.append("not checked")
                continue
            margin = entry.min_margin
            judged = margin is not None and entry.status != "not testable"
            text = f"**{entry.status}**" + (f" (min margin {margin:.3g})" if judged else "")
            if entry.iid is not None:
                text += f"; i.i.d. {describe(entry.iid)}"
            if entry.counterexample is not None:
                when = f" at t = {entry.time:.4g} s" if entry.time is not None else ""
                link = _link(search.folder, entry.counterexample, out)
                text += f": [counterexample]({link}){when}"
            cells.append(text)
        claim = str(CLAIMS.get(name, name)).replace("|", "\\|")
        lines.append(f"| `{name}` | {claim} | " + " | ".join(cells) + " |")
    lines += [
        "",
        "| search | examples | seconds | seed |",
        "|---|---|---|---|",
    ]
    lines += [
        f"| {c} | {s.summary.examples} | {s.summary.raw['seconds']} | {s.summary.seed} |"
        for c, s in zip(columns, searches, strict=True)
    ]
    return lines


def write_claims(
    check_folder: Path,
    out: Path,
    feasible_set: Path | None = None,
    requirements: Sequence[Any] = (),
) -> Path:
    """The claims report from every ``summary.json`` under ``check_folder``, written to ``out``.

    Writes ``out`` (markdown) and, beside it, the registry as JSON (``out`` with the suffix
    ``.json``: ``claims.md`` -> ``claims.json``; see :mod:`verification.claims`). The markdown has
    the registry table (one row per claim of the paper: source, statement, checks, status per
    law, evidence links), the per-search table (one row per property, one column per search: the
    status, the smallest margin, the i.i.d. figure of a ``holds`` when the summary has one, a
    link to the counterexample, or ``not checked``), and the gallery of every counterexample the
    summaries refer to, with its picture (the PNG beside its recording) or ``no picture``. Links
    are relative to ``out``'s folder; both files are written atomically.

    Parameters
    ----------
    check_folder
        Folder holding ``<search>/summary.json``.
    out
        The markdown file.
    feasible_set
        The headline claim's ``feasible-set.json``; by default the one beside ``out``, if any.
    requirements
        STL requirements (:func:`verification.properties.stl.load_file`) whose ``claim`` adds a
        claim to the registry, after the paper's (:func:`verification.claims.requirement_claims`).

    Raises
    ------
    FileNotFoundError
        If ``check_folder`` holds no ``*/summary.json``.
    ValueError
        If one of them is not a summary, ``feasible_set`` is malformed, or ``out`` ends in
        ``.json`` (the registry's own name).
    """
    if out.suffix == ".json":
        raise ValueError(
            f"{out}: the claims report is markdown; its registry goes beside it as .json"
        )
    base = out.parent
    feasible = feasible_set or base / "feasible-set.json"
    claims = PAPER_CLAIMS
    if requirements:
        added = requirement_claims(requirements, read_searches(check_folder))
        claims = (*PAPER_CLAIMS, *added)
    registry = build_registry(check_folder, base, feasible, claims)
    searches = list(registry.searches)
    items = gallery(searches, base)
    lines = [
        "# Claims of the paper, checked",
        "",
        "Regenerated by `python -m verification claims "
        f"{check_folder} --out {out}` from the searches' `summary.json` files, the numerical "
        "checks (Properties 1-3 in `verification/properties/`, the paper's runs in "
        "`verification/claims/`), the proofs of the pointwise claims (`verification/proofs/`) "
        "and, for the headline claim, `feasible-set.json`; "
        f"the same registry as data: [{out.with_suffix('.json').name}]"
        f"({out.with_suffix('.json').name}). Each search varied "
        "the scenario around its base (initial state, masses and estimates, constraint shape, "
        "reference, gains, robot base) and shrank every failure to a minimal example; a "
        "violation is listed only when an independent integrator confirmed it.",
        "",
        *_glance(registry),
        "",
        *_designs(searches),
        "",
        *_details(registry),
        "",
        *_search_table(searches, out),
        "",
        *_gallery_table(items),
    ]
    document = {**registry.to_json(), "gallery": [item.to_json() for item in items]}
    write_atomic(
        out.with_suffix(".json"), (json.dumps(document, indent=2, allow_nan=False) + "\n").encode()
    )
    write_atomic(out, ("\n".join(lines) + "\n").encode())
    return out
