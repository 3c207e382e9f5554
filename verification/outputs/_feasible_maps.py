"""The feasible-set maps as files: each design's sets computed on each scenario, written as
``feasible-set.json`` and one map per scenario (matplotlib, in this layer only)."""

from __future__ import annotations

import contextlib
import json
import math
import time
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from controller import EllipseConstraint, Scenario
from controller.designs import DESIGNS
from verification.files import atomic_target, write_atomic
from verification.search import BISECTIONS, GRID, Feasible, feasible, start_pool, to_json

_COLOURS = {
    "tv-asymmetric-blf": "tab:blue",
    "constant-barrier": "tab:red",
    "quadratic": "tab:green",
}


def draw_map(name: str, scenario: Scenario, by_design: dict[str, Feasible], path: Path) -> None:
    """One figure: the constraint at ``t = 0`` (and the ellipse of (41) as stated), each design's
    guaranteed box (dashed) and observed starts (dots: kept grid starts; crosses: bisected
    boundary points), and the reference (dotted)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Ellipse, Rectangle

    fig, ax = plt.subplots(figsize=(6.4, 6.4))
    kc0 = scenario.signals_at(np.array([0.0]))[1].kc[0]
    ax.add_patch(
        Rectangle((-kc0[0], -kc0[1]), 2 * kc0[0], 2 * kc0[1], fill=False, color="k", lw=1.2)
    )
    if isinstance(scenario.constraint, EllipseConstraint):
        a1, a2 = scenario.constraint.semi_axes
        ax.add_patch(Ellipse((0.0, 0.0), 2 * a1, 2 * a2, fill=False, color="k", lw=0.8, ls="-."))
    for design, f in by_design.items():
        colour = _COLOURS.get(design, "tab:gray")
        xs, ys = np.meshgrid(f.observed.columns, f.observed.rows[1:-1])
        keep = f.observed.members
        ax.scatter(xs[keep], ys[keep], s=2, color=colour, alpha=0.35)
        if f.observed.boundary.size:
            b = f.observed.boundary
            ax.scatter(b[:, 0], b[:, 1], s=4, marker="x", color=colour, lw=0.6)
        if f.guaranteed_box is not None:
            (cx, cy), (hx, hy) = f.guaranteed_box
            ax.add_patch(
                Rectangle((cx - hx, cy - hy), 2 * hx, 2 * hy, fill=False, ls="--", color=colour)
            )
        ax.plot(
            [],
            [],
            color=colour,
            label=f"{design}: guaranteed {f.guaranteed_area * 1e4:.3g} cm², observed "
            f"{f.observed.area * 1e4:.3g} ± {f.observed.uncertainty * 1e4:.2g} cm²",
        )
    t = np.linspace(0, 4 * math.pi, 400)
    xd = scenario.reference.sample(t).xd
    ax.plot(xd[:, 0], xd[:, 1], color="k", lw=0.6, ls=":")
    # What the shapes and marks are, after the designs' figures.
    ax.plot([], [], color="k", lw=1.2, label="the limits |x_i| < kc_i at t = 0")
    if isinstance(scenario.constraint, EllipseConstraint):
        ax.plot([], [], color="k", lw=0.8, ls="-.", label="the ellipse of (41), as stated")
    ax.plot([], [], color="k", lw=0.6, ls=":", label="the reference")
    ax.plot(
        [],
        [],
        color="tab:gray",
        ls="--",
        label="per design: guaranteed box (dashed), observed starts (dots), "
        "bisected boundary points (x)",
    )
    ax.set_aspect("equal")
    ax.set_xlabel("x1(0) [m]")
    ax.set_ylabel("x2(0) [m]")
    ax.set_title(f"{name}: initial positions at rest that keep |x_i| < kc_i")
    ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.13))
    fig.tight_layout()
    with atomic_target(path, suffix=".png") as temporary:
        fig.savefig(temporary, dpi=110)
    plt.close(fig)


#: The least time between two progress lines of one map, in s.
PROGRESS_EVERY = 5.0


def _rows_told(what: str, progress: Callable[[str], None]) -> Callable[[int, int], None]:
    """An ``on_row`` that tells ``progress`` the rows done and the time left (from the rate so
    far), at most every :data:`PROGRESS_EVERY` seconds and at the last row."""
    start = time.perf_counter()
    last = [start]

    def told(done: int, total: int) -> None:
        now = time.perf_counter()
        if now - last[0] < PROGRESS_EVERY and done < total:
            return
        last[0] = now
        left = (now - start) / done * (total - done)
        progress(f"{what}: {done} of {total} rows, about {left:.0f} s left")

    return told


def write_feasible(
    scenarios: dict[str, Scenario],
    out: Path,
    grid: int = GRID,
    bisections: int = BISECTIONS,
    designs: tuple[str, ...] = tuple(DESIGNS),
    progress: Callable[[str], None] | None = None,
    workers: int = 1,
    pool: ProcessPoolExecutor | None = None,
) -> list[Path]:
    """Compute every design's sets on every scenario; write ``feasible-set.json`` and maps.

    ``workers`` processes compute the rows of each set: those of ``pool`` if given (which the
    caller shuts down), else a pool of :func:`start_pool` made here.

    Returns
    -------
    list of Path
        ``feasible-set.json`` and ``feasible-<scenario>.png`` per scenario, each written
        atomically.
    """
    results: dict[str, dict[str, Feasible]] = {}
    files = []
    # One pool for every map: its processes import the harness and load the kernel once.
    with contextlib.ExitStack() as stack:
        if pool is None and workers > 1:
            pool = stack.enter_context(start_pool(workers))
        for name, scenario in scenarios.items():
            results[name] = {}
            for design in designs:
                if progress:
                    progress(f"{name}: {design}")
                told = _rows_told(f"{name}: {design}", progress) if progress else None
                results[name][design] = feasible(
                    scenario, design, grid, bisections, workers, told, pool
                )
            path = out / f"feasible-{name}.png"
            draw_map(name, scenario, results[name], path)
            files.append(path)
    document = to_json(results, grid, bisections)
    path = out / "feasible-set.json"
    write_atomic(path, (json.dumps(document, indent=2) + "\n").encode())
    return [path, *files]
