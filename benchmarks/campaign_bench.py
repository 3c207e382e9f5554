"""Benchmark of campaigns: i.i.d. throughput, search throughput, and scaling over workers.

Prints, all measured in this one run (``nox -s campaign-bench``):

- the i.i.d. phase on paper-static (30-s horizons, law sign-corrected, every trace property):
  scenarios per second on one core, and where the time per scenario goes (drawing, the
  compiled integrator, the rest of ``simulate`` that builds the ``Trace``, the per-step V2
  tolerance of ``bounded``/``lyapunov``, the other properties), medians and means over the
  draws: the ``Trace`` share bounds what batching many scenarios into one compiled call could
  save;
- the targeted search with all eight properties: distinct examples per second, the time of
  the re-checks of violations left out (it is reported beside);
- the same campaign (8 cells of the paper's design, a few seconds each) on a local cluster of
  1 and of 2 workers, and the ratio of wall times; the cluster's and each worker's start-up
  (imports, the compiled kernel loaded from its cache) are timed apart: they are paid once per
  campaign, not per cell; and, beside it, what two busy processes gain over one on this machine
  (a plain loop), the ceiling of any 2-worker ratio here.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import os
import statistics
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from controller import initial_state, paper_static
from verification import campaign, catalog, properties
from verification.fastpath import fast_path
from verification.iid import draw_scenarios, run_iid
from verification.properties import _trace
from verification.search import _check as search
from verification.search import _persist as persist
from verification.simulation import simulate

#: ``simulate``'s defaults: rtol, atol, max_steps, max_state.
BUDGET = (1e-8, 1e-10, 1_000_000, 1e6)


def _timed(run: Callable[[], Any]) -> tuple[Any, float]:
    start = time.perf_counter()
    value = run()
    return value, time.perf_counter() - start


def iid_throughput(n: int) -> None:
    base = paper_static(law="sign-corrected")
    run_iid(base, "sign-corrected", 2, seed=0)  # load the compiled kernel before timing
    result = run_iid(base, "sign-corrected", n, seed=1)
    print(
        f"i.i.d. phase, paper-static, 30-s horizons, {len(catalog.TRACE_PROPERTIES)} trace "
        f"properties: {result.drawn} scenarios in {result.seconds:.2f} s = "
        f"{result.drawn / result.seconds:.1f} scenarios/s on one core (target >= 100); "
        f"acceptance {result.acceptance:.3f}"
    )
    parts: dict[str, list[float]] = {
        "draw": [],
        "integrator": [],
        "Trace": [],
        "V2 tolerance": [],
        "rest": [],
    }
    (scenarios, _, _), drawing = _timed(lambda: draw_scenarios(base, "sign-corrected", n, 1))
    steps = []
    for scenario in scenarios:
        trace, seconds = _timed(lambda s=scenario: simulate(s))

        def integrate(s: Any = scenario) -> object:
            return fast_path(s).integrate(initial_state(s), s.horizon, *BUDGET, s.horizon, False)

        alone = _timed(integrate)[1]
        parts["integrator"].append(alone)
        parts["Trace"].append(seconds - alone)
        steps.append(trace.accepted)
        tolerance, seconds = _timed(lambda t=trace: _trace._step_tolerance(t))
        parts["V2 tolerance"].append(seconds)

        def rest(t: Any = trace, tol: Any = tolerance) -> list[properties.Verdict]:
            return [
                properties.barrier(t),
                properties.constraint(t),
                properties.region(t),
                properties.bounded(t, tol),
                properties.lyapunov(t, tol),
                properties.convergence(t),
            ]

        parts["rest"].append(_timed(rest)[1])
    parts["draw"] = [drawing / n] * n
    for label, average in (("medians", statistics.median), ("means", statistics.fmean)):
        total = sum(average(v) for v in parts.values())
        print(f"  per scenario ({label} over {n}; {average(steps):.0f} accepted steps):")
        for name, values in parts.items():
            share = average(values)
            print(f"    {name:<14} {share * 1e3:8.2f} ms  ({100 * share / total:4.1f} %)")
        print(f"    {'sum':<14} {total * 1e3:8.2f} ms  = {1 / total:.1f} scenarios/s")


def search_throughput(examples: int) -> None:
    """Examples per second of the searches over all eight properties; re-checks timed apart."""
    spent = [0.0]
    real = search.record

    def timed_record(*args: Any, **kwargs: Any) -> search.Counterexample:
        start = time.perf_counter()
        try:
            return real(*args, **kwargs)
        finally:
            spent[0] += time.perf_counter() - start

    # The search records from two places: a tally's first violation and the re-checks of its
    # worst ones.
    search.record = timed_record  # type: ignore[assignment]
    persist.record = timed_record  # type: ignore[assignment]
    try:
        with tempfile.TemporaryDirectory() as out:
            summary = search.run_check(
                paper_static(law="sign-corrected"),
                scenario_name="paper-static",
                law="sign-corrected",
                examples=examples,
                seed=0,
                out=Path(out),
                shrink=False,
                recheck_limit=1,
            )
    finally:
        search.record = real  # type: ignore[assignment]
        persist.record = real  # type: ignore[assignment]
    searching = summary.seconds - spent[0]
    statuses = {n: r.status for n, r in summary.properties.items()}
    print(
        f"targeted search, all {len(statuses)} properties, law sign-corrected: "
        f"{summary.examples} distinct examples in {searching:.1f} s of searching = "
        f"{summary.examples / searching:.1f} examples/s (target >= 40); re-checks "
        f"{spent[0]:.1f} s besides; statuses {statuses}"
    )


def _spin(_: object = None) -> float:
    """A fixed pure-Python loop (about 2 s here): the seconds it took in this process."""
    start = time.perf_counter()
    total = 0
    for i in range(40_000_000):
        total += i * i % 7
    return time.perf_counter() - start


def machine_ceiling(repeats: int) -> float:
    """What two processes get from this machine's cores: a loop alone, then two at once.

    On a shared or virtual machine two busy cores run slower each than one (frequency, a
    sibling hardware thread, a neighbour's load); ``2 alone / slowest of both`` is the most a
    2-worker campaign can gain over 1, whatever the campaign does. Median of ``repeats``.
    """
    ceilings = []
    with multiprocessing.get_context("spawn").Pool(2) as pool:
        pool.map(_spin, [0, 1])  # both processes started and warm
        for _ in range(repeats):
            alone = pool.apply(_spin)
            both = pool.map(_spin, [0, 1])
            ceilings.append(2 * alone / max(both))
    ceiling = statistics.median(ceilings)
    shown = ", ".join(f"{c:.2f}" for c in ceilings)
    print(f"  machine: two busy processes gain {ceiling:.2f} x over one (median of {shown})")
    return ceiling


def scaling(iid: int, examples: int, seeds: int, repeats: int) -> None:
    """The same campaign on 1 and on 2 workers, ``repeats`` times alternately; the median ratio.

    Beside the wall times it prints where a ratio below 2 comes from: the cells' own seconds
    summed (on 2 workers each cell runs while the other core is busy too, which on a shared
    machine slows the cell itself), and the machinery's efficiency, the ideal makespan (the sum
    over the workers) over the wall time.
    """
    # The paper's design alone: cells of similar length, so the ratio measures the workers,
    # not the makespan of one slow cell (a constant-barrier cell runs ~8 times longer).
    cells = campaign.matrix(
        {
            "designs": ["tv-asymmetric-blf"],
            "laws": ["sign-corrected"],
            "seeds": seeds,
            "examples": examples,
            "iid": iid,
            "properties": ["bounded", "lyapunov", "convergence"],
        }
    )
    ratios = []
    for repeat in range(1, repeats + 1):
        walls = {}
        for workers in (1, 2):
            with (
                tempfile.TemporaryDirectory() as out,
                campaign.connect(None, workers) as client,
            ):
                # A worker's start-up (imports, the kernel from its cache) is paid once per
                # campaign, like the cluster's: timed apart, so that the ratio is about cells.
                warm = client.run(campaign.warm_up)
                outcome = campaign.run_campaign(cells, Path(out), client)
                assert not outcome.crashed, outcome.crashed
                merged = json.loads((Path(out) / "campaign.json").read_text())
            walls[workers] = outcome.seconds
            busy = sum(float(c["seconds"]) for c in merged["cells"])
            started = ", ".join(f"{v:.2f}" for v in warm.values())
            print(
                f"  run {repeat}: {len(cells)} cells on {workers} worker(s): "
                f"{walls[workers]:.1f} s; cells' own seconds {busy:.1f} s, machinery efficiency "
                f"{busy / workers / walls[workers]:.2f} (worker start-up before: {started} s)"
            )
        ratios.append(walls[1] / walls[2])
        print(f"  run {repeat}: 2 workers / 1 worker speed-up {ratios[-1]:.2f} x")
    ceiling = machine_ceiling(repeats)
    load = ", ".join(f"{v:.1f}" for v in os.getloadavg())
    ratio = statistics.median(ratios)
    print(
        f"  2 workers / 1 worker speed-up, median of {repeats}: {ratio:.2f} x (target >= 1.8), "
        f"{ratio / ceiling:.2f} of what this machine gives two processes; load average {load} "
        f"on {os.cpu_count()} cores"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--iid", type=int, default=300, help="draws of the i.i.d. measurement")
    parser.add_argument("--examples", type=int, default=100, help="examples of the search")
    parser.add_argument("--cell-iid", type=int, default=300, help="i.i.d. draws per cell")
    parser.add_argument("--cell-examples", type=int, default=40, help="examples per cell")
    parser.add_argument("--cell-seeds", type=int, default=4, help="seeds (cells: 2 per seed)")
    parser.add_argument("--repeats", type=int, default=3, help="alternate 1- and 2-worker runs")
    args = parser.parse_args()
    iid_throughput(args.iid)
    search_throughput(args.examples)
    scaling(args.cell_iid, args.cell_examples, args.cell_seeds, args.repeats)


if __name__ == "__main__":
    main()
