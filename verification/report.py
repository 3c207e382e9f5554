"""Report: the paper's Figures 1-6 regenerated from traces, and a README that shows them.

Files are written to a temporary folder beside the output and moved into place only once all of
them exist, so an interrupted run leaves nothing half-written.
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from collections.abc import Callable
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
from verification._files import write_atomic
from verification.iid import describe
from verification.properties import CLAIMS
from verification.simulation import Trace


def _path(trace: Trace) -> Figure:
    fig, ax = plt.subplots(figsize=(5.2, 4.8))
    constraint = trace.scenario.constraint
    if isinstance(constraint, StaticBox | BreathingBox):
        c = constraint.bound()
        ax.add_patch(Rectangle((-c[0], -c[1]), 2 * c[0], 2 * c[1], fill=False, color="k", lw=1.2))
    if isinstance(constraint, EllipseConstraint):
        a = constraint.semi_axes
        ax.add_patch(Ellipse((0, 0), 2 * a[0], 2 * a[1], fill=False, color="k", lw=1.2))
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
    ax.legend(loc="lower left", fontsize=8)
    ax.set_title("End-effector path in the constrained region")
    return fig


def _position(trace: Trace) -> Figure:
    fig, axes = plt.subplots(2, 1, figsize=(6.4, 4.8), sharex=True)
    for i, ax in enumerate(axes):
        ax.plot(trace.t, trace.x[:, i], color="tab:blue", lw=1.0, label=f"$x_{i + 1}$")
        ax.plot(
            trace.t, trace.xd[:, i], color="tab:red", lw=0.8, ls="--", label=f"$x_{{d{i + 1}}}$"
        )
        ax.plot(trace.t, trace.kc[:, i], color="k", lw=0.8, label=f"$\\pm k_{{c{i + 1}}}$")
        ax.plot(trace.t, -trace.kc[:, i], color="k", lw=0.8)
        ax.set_ylabel(f"$x_{i + 1}$ [m]")
        ax.legend(loc="upper right", fontsize=7, ncol=3)
    axes[-1].set_xlabel("t [s]")
    axes[0].set_title("End-effector position against the limits")
    return fig


def _error(trace: Trace) -> Figure:
    fig, axes = plt.subplots(2, 1, figsize=(6.4, 4.8), sharex=True)
    for i, ax in enumerate(axes):
        ax.plot(trace.t, trace.z[:, i], color="tab:blue", lw=1.0, label=f"$z_{i + 1}$")
        ax.plot(trace.t, trace.kb[:, i], color="tab:green", lw=0.8, label=f"$k_{{b{i + 1}}}$")
        ax.plot(trace.t, -trace.ka[:, i], color="tab:orange", lw=0.8, label=f"$-k_{{a{i + 1}}}$")
        ax.set_ylabel(f"$z_{i + 1}$ [m]")
        ax.legend(loc="upper right", fontsize=7, ncol=3)
    axes[-1].set_xlabel("t [s]")
    axes[0].set_title(f"Tracking error between the limits of {trace.scenario.design}")
    return fig


def _estimates_torque(trace: Trace) -> Figure:
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(6.4, 4.8), sharex=True)
    theta = trace.scenario.robot.theta
    for i, color in enumerate(("tab:blue", "tab:red")):
        top.plot(
            trace.t, trace.theta_hat[:, i], color=color, lw=1.0, label=f"$\\hat\\theta_{i + 1}$"
        )
        top.axhline(theta[i], color=color, lw=0.6, ls=":", label=f"$\\theta_{i + 1}$ (true)")
        bottom.plot(trace.t, trace.tau[:, i], color=color, lw=0.8, label=f"$\\tau_{i + 1}$")
    top.set_ylabel("estimate [kg]")
    bottom.set_ylabel("torque [N m]")
    bottom.set_xlabel("t [s]")
    top.legend(loc="best", fontsize=7, ncol=2)
    bottom.legend(loc="best", fontsize=7)
    top.set_title("Parameter estimates and input torque")
    return fig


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
                + (" and [ERRATA.md](ERRATA.md)." if (out / "ERRATA.md").exists() else "."),
            ]
        lines += _feasible_section(out)
        for name, trace in traces.items():
            lines += ["", f"## {name}", ""]
            for plot, (draw, caption) in PLOTS.items():
                fig = draw(trace)
                file = f"{name}-{plot}.png"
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


def _summary(path: Path) -> dict[str, Any]:
    """A ``summary.json``, checked for the fields the table reads.

    Raises
    ------
    ValueError
        Naming the file and what is wrong with it.
    """
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except ValueError as error:
        raise ValueError(f"{path} is not a summary: {error}") from error
    if not isinstance(data, dict):
        raise ValueError(f"{path} is not a summary: a JSON object is expected")
    for key in ("scenario", "law", "examples", "seconds", "seed"):
        if key not in data:
            raise ValueError(f"{path} is not a summary: no {key!r}")
    entries = data.get("properties")
    if not isinstance(entries, dict) or not all(
        isinstance(e, dict) and isinstance(e.get("status"), str) for e in entries.values()
    ):
        raise ValueError(f"{path} is not a summary: 'properties' must map names to entries")
    return data


def _link(folder: Path, named: str, out: Path) -> str:
    """The path of ``named`` (relative to its summary's folder) as seen from ``out``'s folder."""
    target = folder / named
    if not target.exists() and Path(named).exists():
        target = Path(named)  # summaries written before paths were relative to their folder
    return Path(os.path.relpath(target.resolve(), out.parent.resolve())).as_posix()


def write_claims(check_folder: Path, out: Path) -> Path:
    """A claims table from every ``summary.json`` under ``check_folder``, written to ``out``.

    One row per property any summary checked, one column per (scenario, law) search (and
    seed, when they differ); a cell holds the status, the smallest margin seen, the i.i.d.
    phase's ``k of n; p <= bound`` when it ran, and, for a violation, a link to the
    counterexample (relative to ``out``), or ``not checked`` where that search did not check
    the property.

    Raises
    ------
    FileNotFoundError
        If ``check_folder`` holds no ``*/summary.json``.
    ValueError
        If one of them is not a summary.
    """
    found = sorted(check_folder.glob("*/summary.json"))
    if not found:
        raise FileNotFoundError(f"no */summary.json under {check_folder}")
    summaries = [(path.parent, _summary(path)) for path in found]
    checked = {name for _, s in summaries for name in s["properties"]}
    names = [n for n in CLAIMS if n in checked] + sorted(checked - set(CLAIMS))
    columns = [
        f"{s['scenario']}, law `{s['law']}`"
        + (f", seed {s['seed']}" if len({t["seed"] for _, t in summaries}) > 1 else "")
        + ("" if s.get("state", "finished") == "finished" else f" ({s['state']})")
        for _, s in summaries
    ]
    lines = [
        "# Claims of the paper, checked",
        "",
        "Regenerated by `python -m verification claims "
        f"{check_folder} --out {out}` from the searches' `summary.json` files. Each search varied "
        "the scenario around its base (initial state, masses and estimates, constraint shape, "
        "reference, gains, robot base) and shrank every failure to a minimal example; a "
        "violation is listed only when an independent integrator confirmed it.",
        "",
        "| property | claim | " + " | ".join(columns) + " |",
        "|---|---|" + "---|" * len(columns),
    ]
    for name in names:
        cells = []
        for folder, summary in summaries:
            entry = summary["properties"].get(name)
            if entry is None:
                cells.append("not checked")
                continue
            margin = entry.get("min_margin")
            judged = isinstance(margin, int | float) and entry["status"] != "not testable"
            text = f"**{entry['status']}**" + (f" (min margin {margin:.3g})" if judged else "")
            if isinstance(entry.get("iid"), dict):
                text += f"; i.i.d.: {describe(entry['iid'])}"
            if isinstance(entry.get("json"), str):
                when = f" at t = {entry['time']:.4g} s" if entry.get("time") is not None else ""
                text += f": [counterexample]({_link(folder, entry['json'], out)}){when}"
            cells.append(text)
        claim = str(CLAIMS.get(name, name)).replace("|", "\\|")
        lines.append(f"| `{name}` | {claim} | " + " | ".join(cells) + " |")
    lines += [
        "",
        "| search | examples | seconds | seed |",
        "|---|---|---|---|",
    ]
    lines += [
        f"| {c} | {s['examples']} | {s['seconds']} | {s['seed']} |"
        for c, (_, s) in zip(columns, summaries, strict=True)
    ]
    write_atomic(out, ("\n".join(lines) + "\n").encode())
    return out
