"""The headline claim under torque limits: each design's feasible set per actuator limit.

:func:`write_torque_series` computes the observed feasible set of every design on every
scenario for each limit of a series (and none), and writes ``feasible-torque.json``
(:func:`verification.search.torque_series_to_json`) and ``feasible-torque.png``: the observed
area against the limit per design and scenario, with its uncertainty, and the unlimited
areas beside it (matplotlib, in this layer only). Beside them, the torque each start of the
unlimited maps needs (:func:`verification.search.torque_need`): ``torque-need.json`` and one
map per scenario, ``torque-need-<scenario>.png``.
"""

from __future__ import annotations

import contextlib
import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

from controller import Scenario
from controller.designs import DESIGNS
from verification.catalog import TORQUE_SERIES
from verification.files import atomic_target, write_atomic
from verification.outputs._feasible_maps import _COLOURS, _rows_told
from verification.search import (
    BISECTIONS,
    GRID,
    Feasible,
    TorqueNeed,
    feasible,
    start_pool,
    torque_need_on,
    torque_need_to_json,
    torque_series_to_json,
)


def write_torque_series(
    scenarios: dict[str, Scenario],
    out: Path,
    limits: tuple[float, ...] = TORQUE_SERIES,
    designs: tuple[str, ...] = tuple(DESIGNS),
    grid: int = GRID,
    bisections: int = BISECTIONS,
    workers: int = 1,
    progress: Callable[[str], None] | None = None,
) -> list[Path]:
    """Every design's observed set on every scenario under each limit and none, and the torque
    each start needs; the files.

    Returns ``feasible-torque.json``, ``feasible-torque.png``, ``torque-need.json`` and a
    ``torque-need-<scenario>.png`` per scenario, each written atomically.
    """
    results: dict[str, dict[float | None, dict[str, Feasible]]] = {}
    needs: dict[str, dict[str, TorqueNeed]] = {}
    with contextlib.ExitStack() as stack:
        pool = stack.enter_context(start_pool(workers)) if workers > 1 else None
        for name, scenario in scenarios.items():
            needs[name] = {}
            for design in designs:
                what = f"{name}: the torque each start needs, {design}"
                if progress:
                    progress(what)
                told = _rows_told(what, progress) if progress else None
                needs[name][design] = torque_need_on(scenario, design, grid, pool, told)
            results[name] = {}
            for limit in (None, *sorted(limits)):
                limited = scenario.replace(torque_limit=None if limit is None else (limit, limit))
                results[name][limit] = {}
                for design in designs:
                    what = (
                        f"{name}, tau_max {'none' if limit is None else f'{limit:g} N m'}: {design}"
                    )
                    told = _rows_told(what, progress) if progress else None
                    if progress:
                        progress(what)
                    results[name][limit][design] = feasible(
                        limited, design, grid, bisections, workers, told, pool
                    )
    document = torque_series_to_json(results, grid, bisections)
    json_path = out / "feasible-torque.json"
    write_atomic(json_path, (json.dumps(document, indent=2) + "\n").encode())
    figure = out / "feasible-torque.png"
    draw_torque_series(document, figure)
    need = torque_need_to_json(needs, grid)
    need_path = out / "torque-need.json"
    write_atomic(need_path, (json.dumps(need, indent=2) + "\n").encode())
    maps = []
    for name in needs:
        maps.append(out / f"torque-need-{name}.png")
        draw_torque_need(name, need["scenarios"][name], maps[-1])
    return [json_path, figure, need_path, *maps]


def draw_torque_need(name: str, by_design: dict[str, Any], path: Path) -> None:
    """One panel per design: the larger joint's peak torque from each start, log colour scale;
    blank where the start is not in the observed set."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np
    from matplotlib.colors import LogNorm

    designs = list(by_design)
    peaks = {
        d: np.array(
            [[np.nan if p is None else max(p) for p in row] for row in by_design[d]["peak"]]
        )
        for d in designs
    }
    finite = np.concatenate([v[np.isfinite(v)] for v in peaks.values()])
    norm = LogNorm(vmin=max(float(finite.min()), 1e-3), vmax=float(finite.max()))
    fig, axes = plt.subplots(
        1,
        len(designs),
        figsize=(4.4 * len(designs) + 1.2, 4.6),
        squeeze=False,
        layout="constrained",
    )
    image = None
    for ax, design in zip(axes[0], designs, strict=True):
        entry = by_design[design]
        (cx, cy), (hx, hy) = entry["start_box"]
        image = ax.imshow(
            peaks[design],
            origin="lower",
            extent=(cx - hx, cx + hx, cy - hy, cy + hy),
            norm=norm,
            cmap="viridis",
            aspect="auto",  # the designs' start boxes differ in size by a factor of 15
        )
        largest, median = entry["largest_peak"], entry["median_peak"]
        figures = (
            f"median {median:.3g}, largest {largest:.3g} N m"
            if largest is not None
            else "none kept"
        )
        ax.set_title(
            f"{design}\n{entry['kept']} of {entry['starts']} starts kept; {figures}", fontsize=9
        )
        ax.set_xlabel("x1(0) [m]")
        ax.set_ylabel("x2(0) [m]")
    fig.suptitle(
        f"{name}: peak |tau_i| (larger joint) from each start at rest, ideal actuator; "
        "blank: not kept",
        fontsize=10,
    )
    if image is not None:
        fig.colorbar(image, ax=axes[0].tolist(), label="peak torque [N m], log scale")
    with atomic_target(path, suffix=".png") as temporary:
        fig.savefig(temporary, dpi=110)
    plt.close(fig)


def draw_torque_series(document: dict[str, Any], path: Path) -> None:
    """The observed area against the limit, one panel per scenario, one line per design.

    Error bars are the areas' uncertainties; a dotted line at each design's unlimited
    observed area, and the paper design's unlimited guaranteed area dashed.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D

    names = list(document["scenarios"])
    fig, axes = plt.subplots(1, len(names), figsize=(5.2 * len(names), 5.2), squeeze=False)
    for ax, name in zip(axes[0], names, strict=True):
        limits = document["scenarios"][name]["limits"]
        finite = sorted((k for k in limits if k != "none"), key=float)
        x = [float(k) for k in finite]
        for design in limits["none"]:
            colour = _COLOURS.get(design, "tab:gray")
            y = [limits[k][design]["observed_area"] * 1e4 for k in finite]
            err = [limits[k][design]["observed_uncertainty"] * 1e4 for k in finite]
            ax.errorbar(x, y, yerr=err, color=colour, marker="o", ms=3, capsize=2, label=design)
            free = limits["none"][design]["observed_area"] * 1e4
            ax.axhline(free, color=colour, ls=":", lw=0.8)
        guaranteed = limits["none"].get("tv-asymmetric-blf", {}).get("guaranteed_area")
        if guaranteed:
            ax.axhline(guaranteed * 1e4, color="k", ls="--", lw=0.8)
        ax.set_xscale("log")
        ax.set_yscale("log")  # the designs' areas differ by two orders of magnitude
        ax.set_xticks(x, [f"{v:g}" for v in x])
        ax.minorticks_off()
        ax.set_xlabel("torque limit tau_max per joint [N m]")
        ax.set_ylabel("observed feasible starts [cm², log scale]")
        ax.set_title(f"{name}: feasible starts under a torque limit")
    handles, labels = axes[0][0].get_legend_handles_labels()
    handles += [
        Line2D([], [], color="tab:gray", ls=":", lw=0.8),
        Line2D([], [], color="k", ls="--", lw=0.8),
    ]
    labels += [
        "dotted: the design's observed area without a limit",
        "dashed: the paper's guaranteed area without a limit (Theorem 1)",
    ]
    fig.legend(handles, labels, loc="lower center", ncol=1 if len(names) == 1 else 2, fontsize=8)
    fig.tight_layout(rect=(0.0, 0.12 if len(names) > 1 else 0.24, 1.0, 1.0))
    with atomic_target(path, suffix=".png") as temporary:
        fig.savefig(temporary, dpi=110)
    plt.close(fig)
