"""Benchmark: median wall time per simulation of the paper's static scenario (30 s, rtol = 1e-8).

Prints the fast path (whole ``simulate`` call, and the compiled integrator alone), the reference
path (scipy's DOP853 on ``controller``) and the numpy + ``solve_ivp`` baseline of
``baseline.py``, then the ratios, all measured in this one run; then the examples per second of
the property search, the time to a minimal, confirmed, recorded counterexample on the two
searches users run first, and the barrier: each re-check of an approach to it decided (in the
gap coordinates) and how fast the corrected-law barrier search runs; and the median time to
certify the committed region exits on balls. Run with ``nox -s bench``.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).parent))

import baseline
import numpy as np

import verification.fastpath
from controller import (
    SCENARIOS,
    Gains,
    Lissajous,
    Scenario,
    StaticBox,
    initial_state,
    paper_dynamic,
    paper_static,
)
from verification import catalog, simulate
from verification.fastpath import fast_path
from verification.rechecks import CERTIFY_BUDGET, certify_all, confirm
from verification.search import run_check


def median_seconds(run: Callable[[], object], repeats: int) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        run()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--fast-repeats", type=int, default=50)
    parser.add_argument("--slow-repeats", type=int, default=3)
    parser.add_argument("--examples", type=int, default=300, help="examples of the search")
    parser.add_argument("--seeds", type=int, default=7, help="seeds of the counterexample timing")
    parser.add_argument(
        "--long",
        action="store_true",
        help="also time reproduce, the test sessions and the campaign (about half an hour)",
    )
    args = parser.parse_args()
    scenario = paper_static(horizon=30.0)
    path = fast_path(scenario)
    y0 = initial_state(scenario)

    def kernel_only() -> object:
        return path.integrate(
            y0, scenario.horizon, 1e-8, 1e-10, 1_000_000, 1e6, scenario.horizon, False
        )

    simulate(scenario)  # compile (or load the cached compilation) before timing
    print(
        f"paper-static, horizon {scenario.horizon:g} s, rtol 1e-8, one process (pid {os.getpid()})"
    )
    rows = {
        "fast path, simulate() with Trace": median_seconds(
            lambda: simulate(scenario, rtol=1e-8), args.fast_repeats
        ),
        "fast path, compiled integrator only": median_seconds(kernel_only, args.fast_repeats),
        "reference path, DOP853 on controller/": median_seconds(
            lambda: simulate(scenario, rtol=1e-8, method="DOP853"), args.slow_repeats
        ),
        "baseline, numpy + solve_ivp RK45": median_seconds(
            lambda: baseline.simulate(30.0, rtol=1e-8), args.slow_repeats
        ),
    }
    for name, seconds in rows.items():
        print(f"  {name:<40} median {seconds * 1e3:10.2f} ms")
    base = rows["baseline, numpy + solve_ivp RK45"]
    fast = rows["fast path, simulate() with Trace"]
    print(f"  baseline / fast path (simulate)        {base / fast:10.1f} x  (target >= 100 x)")
    kernel = rows["fast path, compiled integrator only"]
    print(f"  baseline / fast path (integrator)      {base / kernel:10.1f} x")
    ref = rows["reference path, DOP853 on controller/"]
    print(f"  reference / fast path (simulate)       {ref / fast:10.1f} x")
    print(f"  fast path per simulation               {fast * 1e3:10.2f} ms (target < 15 ms)")
    startup = median_seconds(
        lambda: subprocess.run(
            [sys.executable, "-m", "verification", "laws"], check=True, capture_output=True
        ),
        5,
    )
    print(f"  command line start-up (laws)           {startup * 1e3:10.2f} ms (target < 1 s)")
    bare = median_seconds(
        lambda: subprocess.run([sys.executable, "-c", "pass"], check=True, capture_output=True), 5
    )
    helped = median_seconds(
        lambda: subprocess.run(
            [sys.executable, "-m", "verification", "--help"], check=True, capture_output=True
        ),
        5,
    )
    print(
        f"  python -m verification --help          {helped * 1e3:10.2f} ms (target <= 200 ms; "
        f"was 510 ms; the interpreter alone {bare * 1e3:.0f} ms)"
    )
    throughput(args.examples)
    found = counterexamples(args.seeds)
    peers = peer(args.seeds)
    barrier_rechecks()
    barrier_search(args.examples)
    plugin_search(args.examples)
    stl_cost(args.fast_repeats)
    map_starts(fast, args.slow_repeats * 5)
    torque_limits(args.slow_repeats * 5)
    certifications()
    waits(fast, helped, found, peers, args.long)


def map_starts(simulation: float, repeats: int) -> None:
    """One start of each design's feasible-set map (at rest at ``xd(0)``, paper-static, the
    law the maps run): the map's own answer (``verification.search._feasible._kept_run``: DOP853
    judged inside its steps where the field is smooth, else the 5(4) pair) against the fast
    path's run alone (the 5(4) pair with ``region``); the two take turns, medians of
    ``repeats`` each."""
    from verification.fastpath import _dop853, _kernel, fast_path
    from verification.search._feasible import _kept_run, _reference_start
    from verification.simulation import DEFAULT_ATOL, DEFAULT_RTOL, fast_run

    print("a feasible-set map's start (paper-static, at rest at xd(0), law sign-corrected):")
    base = paper_static(law="sign-corrected", initial_velocity=(0.0, 0.0))
    for design in ("tv-asymmetric-blf", "constant-barrier", "quadratic"):
        start = base.replace(design=design, initial_position=_reference_start(base))
        packed, y0 = _kernel.pack(start), initial_state(start)
        pair = _dop853.keeps_region(
            y0, start.horizon, *packed, DEFAULT_RTOL, DEFAULT_ATOL, 1_000_000, 1e6,
            _dop853.BETWEEN,
        )  # fmt: skip
        used = (
            "5(4): a kinked field" if pair[0] == _dop853.NOT_SMOOTH else f"8(5,3), {pair[1]} steps"
        )
        path = fast_path(start)
        runs: dict[str, Callable[[], object]] = {
            "map": lambda path=path, y0=y0: _kept_run(path, y0),
            "own": lambda start=start: fast_run(start, region=True),
        }
        times: dict[str, list[float]] = {key: [] for key in runs}
        for _ in range(repeats):
            for key, run in runs.items():
                began = time.perf_counter()
                run()
                times[key].append(time.perf_counter() - began)
        on_map, on_own = (statistics.median(times[key]) for key in runs)
        print(
            f"  {design:<18} map {on_map * 1e3:6.2f} ms ({used}), 5(4) pair alone "
            f"{on_own * 1e3:6.2f} ms ({fast_run(start, region=True)[4]} steps): "
            f"{on_own / on_map:4.2f} x; a start is {on_map / simulation:4.2f} simulations"
        )


def torque_limits(repeats: int) -> None:
    """The cost of a torque limit: each design's run of the paper's static scenario (law
    sign-corrected, the campaign's start) ideal and under limits that cut its torque hard, a
    little, and never; the runs take turns, medians of ``repeats`` each, and the accepted steps
    say where the time goes (a cut torque is a kink the 5(4) pair steps through)."""
    from verification.scenarios import design_base

    print("a torque limit's cost (paper-static, law sign-corrected, simulate() with Trace):")
    for design in ("tv-asymmetric-blf", "constant-barrier", "quadratic"):
        ideal = design_base("paper-static", design, law="sign-corrected")
        runs = {"none": ideal} | {
            f"{v:g} N m": ideal.replace(torque_limit=(v, v)) for v in (0.5, 5.0, 1e3)
        }
        for scenario in runs.values():
            simulate(scenario)  # load the kernel of this design first
        times: dict[str, list[float]] = {key: [] for key in runs}
        for _ in range(repeats):
            for key, scenario in runs.items():
                began = time.perf_counter()
                simulate(scenario)
                times[key].append(time.perf_counter() - began)
        free = statistics.median(times["none"])
        cells = []
        for key, scenario in runs.items():
            trace = simulate(scenario)
            seconds = statistics.median(times[key])
            cut = float(np.mean(np.any(np.asarray(trace.tau_applied) != trace.tau, axis=1)))
            ended = "" if trace.status.completed else f", stops at {trace.t[-1]:.3g} s"
            cells.append(
                f"{key}: {seconds * 1e3:6.2f} ms, {trace.accepted} steps{ended}, cut at "
                f"{cut:3.0%} of them" + ("" if key == "none" else f", {seconds / free:4.2f} x")
            )
        print(f"  {design:<18} " + "; ".join(cells))


#: The searches a user runs first: the printed law into the barrier, a dynamic exit from the
#: ellipse under the corrected law.
SEARCHES = (
    ("paper-static", "paper", "barrier"),
    ("paper-dynamic", "sign-corrected", "region"),
)


def counterexamples(seeds: int) -> dict[str, float]:
    """Seconds from the start of the search to its first violation and to the minimal,
    confirmed, recorded counterexample, and of the whole ``check`` process, over seeds; the
    medians of the whole process and of the first violation, by search. The first violation is
    timed twice: in the ``check`` process, where the search's first simulations load the
    compiled kernel from numba's cache, and in this process, where it is loaded already (as for
    the peer falsifier of :mod:`peer`)."""
    medians = {}
    for scenario, law, name in SEARCHES:
        first, final, whole, outcomes = [], [], [], []
        for seed in range(seeds):
            with tempfile.TemporaryDirectory() as out:
                command = [sys.executable, "-m", "verification", "check", "--scenario", scenario]
                command += ["--law", law, "--properties", name, "--seed", str(seed)]
                command += ["--examples", "200", "--out", out]
                start = time.perf_counter()
                subprocess.run(command, capture_output=True, check=False)
                whole.append(time.perf_counter() - start)
                entry = json.loads((Path(out) / "summary.json").read_text())["properties"][name]
            first.append(entry["seconds_to_first_violation"] or math.nan)
            final.append(entry["seconds_to_counterexample"] or math.nan)
            outcomes.append(entry.get("outcome", entry["status"]))
        loaded = [_first_violation_loaded(scenario, law, name, seed) for seed in range(seeds)]
        print(
            f"check --scenario {scenario} --law {law} --properties {name}, seeds 0-{seeds - 1}:"
            f" first violation median {statistics.median(first):.2f} s (kernel loaded already:"
            f" {statistics.median(loaded):.3f} s), minimal confirmed recorded counterexample"
            f" median {statistics.median(final):.2f} s (slowest {max(final):.2f} s), whole"
            f" process median {statistics.median(whole):.2f} s (target <= 2 s); outcomes"
            f" {outcomes}"
        )
        medians[f"{scenario} {law} {name}"] = statistics.median(whole)
        medians[f"{scenario} {law} {name} first"] = statistics.median(first)
        medians[f"{scenario} {law} {name} loaded"] = statistics.median(loaded)
    return medians


def _first_violation_loaded(scenario: str, law: str, name: str, seed: int) -> float:
    """Seconds from the start of the search to its first violation, in this process (the
    kernel loaded by the runs before), without shrinking."""
    with tempfile.TemporaryDirectory() as out:
        summary = run_check(
            SCENARIOS[scenario].make(law=law),
            scenario_name=scenario,
            law=law,
            examples=200,
            seed=seed,
            out=Path(out),
            names=(name,),
            shrink=False,
        )
    seconds = summary.properties[name].first_violation_seconds
    return math.nan if seconds is None else seconds


def peer(seeds: int) -> dict[str, float]:
    """PSY-TaLiRo's uniform random search and dual annealing on the first search of
    :data:`SEARCHES`, each sample one in-process ``simulate``: the median seconds and samples to
    the first falsifying sample (:mod:`peer`)."""
    import peer as falsifier

    found = falsifier.peer_first_violation(seeds)
    if found is None:
        print("peer falsifier: psy-taliro is not installed (nox -s bench installs it)")
        return {}
    medians = {}
    for optimizer, runs in found.items():
        seconds = statistics.median(s for s, _ in runs)
        samples = statistics.median(n for _, n in runs)
        print(
            f"peer falsifier PSY-TaLiRo {optimizer}, printed-law barrier on paper-static, seeds "
            f"1-{seeds}: first falsifying sample median {seconds:.3f} s, {samples:g} simulations"
            f" (each run: {[(round(s, 3), n) for s, n in runs]})"
        )
        medians[optimizer] = seconds
    return medians


#: The properties of the throughput searches: all but region, which the correct controller
#: fails too (the limits (41) are not the ellipse), so its shrinking would be timed.
SEARCHED = tuple(n for n in catalog.PROPERTIES if n != "region")


def _corrected_search(design: str, examples: int, seed: int = 0) -> Any:
    """The search of :data:`SEARCHED` around paper-static under the corrected law, without
    shrinking: its summary."""
    with tempfile.TemporaryDirectory() as out:
        return run_check(
            paper_static(law="sign-corrected", design=design),
            scenario_name="paper-static",
            law="sign-corrected",
            examples=examples,
            seed=seed,
            out=Path(out),
            names=SEARCHED,
            shrink=False,
        )


def throughput(examples: int) -> None:
    """Examples per second of the property search, Hypothesis included (no failure to shrink)."""
    names = SEARCHED
    summary = _corrected_search("tv-asymmetric-blf", examples)
    others = {
        n: r.status
        for n, r in summary.properties.items()
        if r.status not in ("holds", "not testable")
    }
    print(
        f"search around paper-static (30-s horizons, law sign-corrected, {len(names)} properties):"
        f" {summary.examples} examples in {summary.seconds:.1f} s = "
        f"{summary.examples / summary.seconds:.1f} distinct examples/s (target >= 30)"
        + (f"; not holding: {others}" if others else "")
    )


def _approaches() -> dict[str, Scenario]:
    """Barrier approaches of every kind the re-check must decide: bounces of each design with a
    barrier, 1e-10 to 1e-60 deep (the fast path had stopped at such bounces), a bounce deeper
    than the coordinates follow, and a barrier that is truly crossed."""
    static = paper_static(law="sign-corrected")
    xd0 = static.signals_at(np.array([0.0]))[0].xd[0]
    out = {
        f"paper-static, 0.999 kc at {v:g} m/s outward": static.replace(
            initial_position=(0.14985, -0.1485), initial_velocity=(v, -v)
        )
        for v in (0.5, 1.0, 2.0)
    }
    out |= {
        f"paper-dynamic, near the edge at {v:g} m/s": paper_dynamic(
            law="sign-corrected", initial_position=(0.0, 0.1069), initial_velocity=(v, v)
        )
        for v in (1.0, 3.0)
    }
    out |= {
        f"constant-barrier, 0.99 K at {v:g} m/s": static.replace(
            design="constant-barrier",
            initial_position=(float(xd0[0]) + 0.0099, 0.0),
            initial_velocity=(v, 0.0),
        )
        for v in (1.0, 3.0)
    }
    out["an approach along the edge (V2(0) = 204)"] = Scenario(
        theta_hat0=(1.5, -1.0),
        initial_position=(0.13270046775299787, 0.09307421581618258),
        initial_velocity=(-0.865697009638696, 1e-08),
        elbow=-1,
        constraint=StaticBox(half_width=(0.14744496416999764, 0.09316738319938196)),
        reference=Lissajous(
            amplitude=(0.0074276225612318015, 0.04295028394229375),
            rate=(0.3507579502162552, 0.3507579502162552),
            phase=(-0.2153447237179833, 0.0),
            center=(0.0, 0.0015703839848019388),
        ),
        gains=Gains(Gamma=(0.01, 0.01)),
        law="sign-corrected",
    )
    out["deeper than the coordinates follow (3000 m/s)"] = static.replace(
        initial_position=(0.149, 0.0), initial_velocity=(3000.0, 0.0), horizon=1.0
    )
    out["a capped coupling that crosses"] = static.replace(
        law="mutant-coupling-capped", initial_position=(0.1485, 0.0), initial_velocity=(1.0, 0.0)
    )
    return out


def barrier_rechecks() -> None:
    """Each barrier re-check decided in <= 5 s: the whole-horizon DOP853 re-check at rtol 1e-10
    in the gap coordinates, its outcome and the closest approach."""
    assert verification.fastpath.MUTANTS  # registers the mutant laws
    print("barrier re-checks (DOP853 rtol 1e-10 in the gap coordinates, the whole horizon):")
    seconds = []
    for name, scenario in _approaches().items():
        start = time.perf_counter()
        found, trace = confirm(scenario, "barrier")
        seconds.append(time.perf_counter() - start)
        gap = float(np.min(trace.gap)) if trace is not None else math.nan
        print(f"  {name:<48} {seconds[-1]:6.2f} s  {found.outcome:<13} least 1 - |xi| {gap:.2e}")
    print(
        f"  median {statistics.median(seconds):.2f} s, slowest {max(seconds):.2f} s "
        "(target: each <= 5 s)"
    )


def certifications() -> None:
    """The median time to certify the committed region exits (the corpus's and the committed
    campaign's cells'), each with the budget of 60 s; how many certify, and the slowest."""
    root = Path(__file__).resolve().parents[1]
    paths = sorted((root / "tests" / "corpus").glob("*region*.json"))
    paths += sorted((root / "reports" / "campaign" / "cells").glob("*/region-*.json"))
    print(
        f"certification of the committed region exits ({len(paths)}, budget {CERTIFY_BUDGET:g} s):"
    )
    found = certify_all(paths)
    for path, certificate in found.items():
        print(
            f"  {(path.parent.name + '/' + path.name)[-60:]:<60} {certificate.seconds:6.1f} s  "
            f"{certificate.outcome:<13} t = {certificate.time:.4g} s"
        )
    # A run that ends at the barrier or in a blow-up is not integrated (0 steps): not timed.
    seconds = [c.seconds for c in found.values() if c.steps]
    certified = [c.seconds for c in found.values() if c.certified]
    shown = f"{statistics.median(certified):.1f} s" if certified else "none certified"
    overall = f"{statistics.median(seconds):.1f} s" if seconds else "none integrated"
    print(
        f"  median {overall} over the {len(seconds)} integrated ({len(found) - len(seconds)} "
        f"ending at the barrier or in a blow-up, not integrated), {shown} over the "
        f"{len(certified)} certified (target: each <= {CERTIFY_BUDGET:g} s)"
    )


def barrier_search(examples: int) -> None:
    """Examples per second of the barrier search under the corrected law, re-checks included."""
    for name, base in (
        ("paper-static", paper_static(law="sign-corrected")),
        ("paper-dynamic", paper_dynamic(law="sign-corrected")),
    ):
        with tempfile.TemporaryDirectory() as out:
            summary = run_check(
                base,
                scenario_name=name,
                law="sign-corrected",
                examples=examples,
                seed=1,
                out=Path(out),
                names=("barrier",),
            )
        result = summary.properties["barrier"]
        print(
            f"barrier search around {name}, law sign-corrected: {summary.examples} examples in "
            f"{summary.seconds:.1f} s = {summary.examples / summary.seconds:.1f} examples/s "
            f"(target >= 30), status {result.status}, {result.violations} violations"
        )


def plugin_search(examples: int) -> None:
    """The search of :func:`throughput` on the paper's design, on the paper's log barrier as a
    plug-in (benchmarks/log_plugin.py: the same closed loop through the generated fast path,
    which isolates that path's cost) and on the example plug-in (examples/rational-barrier:
    another shape, whose runs take other steps), in turns."""
    from log_plugin import LogBarrierPlugin

    from controller.designs import designs, register_design
    from verification import simulate

    register_design(LogBarrierPlugin())
    chosen = ["tv-asymmetric-blf", LogBarrierPlugin.name]
    if "rational-blf" in designs():
        chosen.append("rational-blf")
    else:
        print("plug-in search: rational-blf is not installed (examples/rational-barrier)")
    for design in chosen:  # every compiled function a search uses, once per cache
        _corrected_search(design, 5)
    # The designs take turns, seed by seed: the machine's speed drifts over minutes (the same
    # search has run at 29 and at 41 examples/s within one bench), and turns share the drift.
    examples_, seconds = dict.fromkeys(chosen, 0), dict.fromkeys(chosen, 0.0)
    for seed in range(PLUGIN_TURNS):
        for design in chosen:
            summary = _corrected_search(design, max(1, examples // PLUGIN_TURNS), seed)
            examples_[design] += summary.examples
            seconds[design] += summary.seconds
    rates = {design: examples_[design] / seconds[design] for design in chosen}
    for design in chosen:
        steps = len(simulate(paper_static(law="sign-corrected", design=design)).t)
        print(
            f"search around paper-static, design {design} ({len(SEARCHED)} properties, seeds "
            f"0-{PLUGIN_TURNS - 1} in turns): {examples_[design]} examples in "
            f"{seconds[design]:.1f} s = {rates[design]:.1f}/s ({steps} steps on the base scenario)"
        )
    for design in chosen[1:]:
        ratio = rates["tv-asymmetric-blf"] / rates[design]
        print(f"  built-in / {design:<26} {ratio:10.2f} x examples/s (target <= 1.5 x)")


#: Seeds of the plug-in comparison, each design's search taking its turn at each.
PLUGIN_TURNS = 3


#: Requirements of the kinds users write: a bound at every instant, the built-in barrier on its
#: exact margins, a settling time, and nested bounded windows.
STL_FORMULAS = (
    "always (abs(tau1) < 50 and abs(tau2) < 50)",
    "always (gap1 > 0 and gap2 > 0)",
    "eventually[0:10] always (abs(z1) < 0.01 and abs(z2) < 0.01)",
    "always[0:20] (abs(z1) > 0.05 -> eventually[0:2] (abs(z1) < 0.02))",
)


def stl_cost(repeats: int) -> None:
    """The STL monitor's cost per trace against the simulation it judges and RTAMT's own
    discrete- and dense-time offline monitors on the same trace (median of ``repeats``)."""
    from verification import simulate
    from verification.properties import stl

    scenario = paper_static(law="sign-corrected")
    trace = simulate(scenario)
    simulation = median_seconds(lambda: simulate(scenario), repeats)
    signals = stl.signals_of(trace)
    print(
        f"STL monitor on the paper-static run ({len(trace.t)} steps; one simulation "
        f"{simulation * 1e3:.1f} ms, signals included):"
    )
    try:
        import rtamt
    except ImportError:
        rtamt = None
    for formula in STL_FORMULAS:
        requirement = stl.Requirement("r", formula)
        ours = median_seconds(lambda r=requirement: stl.robustness(r, signals), repeats)
        line = f"  {formula[:58]:<58} {ours * 1e3:7.3f} ms ({ours / simulation:.3f} of a run)"
        if rtamt is not None:
            discrete, dense = _rtamt_seconds(rtamt, formula, signals, max(1, repeats // 10))
            line += f"; RTAMT discrete {discrete * 1e3:.0f} ms, dense {dense * 1e3:.0f} ms"
        print(line)


def _rtamt_seconds(rtamt: Any, formula: str, signals: dict, repeats: int) -> tuple[float, float]:
    """RTAMT's discrete- and dense-time offline monitors on the same signals, median seconds."""
    from verification.properties import stl

    discrete = rtamt.StlDiscreteTimeOfflineSpecification()
    dense = rtamt.StlDenseTimeOfflineSpecification()
    for spec in (discrete, dense):
        for name in stl.TRACE_SIGNALS:
            spec.declare_var(name, "float")
        spec.spec = formula
        spec.parse()
    t = signals["t"].tolist()
    data = {"time": t, **{k: v.tolist() for k, v in signals.items()}}
    pairs = [[k, list(zip(t, v.tolist(), strict=True))] for k, v in signals.items()]
    return (
        median_seconds(lambda: discrete.evaluate(data), repeats),
        median_seconds(lambda: dense.evaluate(*pairs), repeats),
    )


#: The rows of what a user waits for, with the figure measured before this work (the issue's,
#: on a machine where one simulation took about 10 ms) and the target.
WAITS = (
    ("check paper-static, printed law, barrier: whole process", "4.4-5.6 s", "<= 2 s"),
    ("the same, first raw violation in the check process", "0.68-0.85 s", "<= 0.1 s"),
    ("the same, first raw violation, kernel loaded already", "-", "<= 0.1 s"),
    ("peer PSY-TaLiRo uniform random, first falsifying sample", "0.18-0.21 s", "above row 3"),
    ("peer PSY-TaLiRo dual annealing, first falsifying sample", "0.18-0.21 s", "above row 3"),
    ("the kernel compiled: first simulation, numba's cache empty", "18 s", "-"),
    ("reproduce --out (the README's main job), cache warm", "252 s cold", "-"),
    ("reproduce --out, numba's cache empty (compilation included)", "252 s", "<= 90 s"),
    ("pytest of nox -s tests (-n 2, this checkout)", "8 min 15 s", "<= 4 min for the session"),
    ("the committed claims campaign (nox -s reports)", "1,061 s", "<= 300 s"),
    ("a campaign whose cells are all finished (resume)", "17 s", "<= 3 s"),
    ("python -m verification --help", "0.51 s", "<= 0.2 s"),
)


#: Exit statuses of a finished campaign: its verdicts (``verification.catalog.EXIT_CODES``:
#: all hold, a confirmed violation, undecided). A crash, a refusal or an interruption is not.
VERDICTS = (0, 1, 5)


def _seconds(
    command: list[str],
    cwd: Path | None = None,
    ok: tuple[int, ...] = (0,),
    cold: bool = False,
) -> float | None:
    """Wall seconds of ``command``; ``None`` (and its last lines printed) if it ended with a
    status outside ``ok``: a run that failed is not a time to quote. With ``cold``, numba's
    cache (``NUMBA_CACHE_DIR``) and the generated modules' (``BLF_HARNESS_CACHE``) are new,
    empty folders: every kernel the command needs is compiled in it, as on a fresh install."""
    env = None
    with contextlib.ExitStack() as stack:
        if cold:
            numba_cache = stack.enter_context(tempfile.TemporaryDirectory())
            generated = stack.enter_context(tempfile.TemporaryDirectory())
            env = {**os.environ, "NUMBA_CACHE_DIR": numba_cache, "BLF_HARNESS_CACHE": generated}
        start = time.perf_counter()
        done = subprocess.run(
            command, capture_output=True, check=False, cwd=cwd, text=True, env=env
        )
        seconds = time.perf_counter() - start
    if done.returncode not in ok:
        tail = (done.stdout + done.stderr).strip().splitlines()[-5:]
        print(f"  {' '.join(command[1:4])}... exited {done.returncode}: " + " | ".join(tail))
        return None
    return seconds


def _one_simulation() -> float:
    """Median seconds of one 30-s paper-static simulation (9 runs), in this process."""
    scenario = paper_static(horizon=30.0)
    return median_seconds(lambda: simulate(scenario, rtol=1e-8), 9)


def _around(command: list[str], **options: Any) -> tuple[float | None, float]:
    """:func:`_seconds` of ``command`` and the seconds of one simulation while it ran: the mean
    of one measured just before it and one just after. A shared machine drifts over a long
    bench (one simulation took 10.7 ms at the start of a run and 15.1 ms twenty minutes
    later), so each long row is counted in the simulations of its own time."""
    before = _one_simulation()
    value = _seconds(command, **options)
    return value, 0.5 * (before + _one_simulation())


def waits(
    simulation: float,
    helped: float,
    found: dict[str, float],
    peers: dict[str, float],
    long: bool,
) -> None:
    """Every row of what a user waits for: now, before, the target, and now as a multiple of
    one 30-s paper-static simulation (machines of one kind differ ~2x): measured at the start
    of this run for the rows timed then, around each row for those timed here."""
    root = Path(__file__).parents[1]
    verify = [sys.executable, "-m", "verification"]
    rows = [name for name, _, _ in WAITS]
    now: dict[str, float | None] = dict.fromkeys(rows)
    speed = dict.fromkeys(rows, simulation)
    now[rows[0]] = found.get("paper-static paper barrier")
    now[rows[1]] = found.get("paper-static paper barrier first")
    now[rows[2]] = found.get("paper-static paper barrier loaded")
    now[rows[3]] = peers.get("uniform random")
    now[rows[4]] = peers.get("dual annealing")
    now[rows[11]] = helped
    first = "from controller import paper_static; from verification import simulate; "
    cold_first = [sys.executable, "-c", first + "simulate(paper_static())"]
    now[rows[5]], speed[rows[5]] = _around(cold_first, cold=True)
    if (root / "reports" / "campaign" / "cells").is_dir():
        resume = [*verify, "campaign", "--out", "reports/campaign", "--iid", "2000"]
        _seconds(resume, root, VERDICTS)  # renders the tables if their inputs changed
        now[rows[10]], speed[rows[10]] = _around(resume, cwd=root, ok=VERDICTS)
    if long:
        for row, cold in ((rows[6], False), (rows[7], True)):
            with tempfile.TemporaryDirectory() as out:
                reproduce = [*verify, "reproduce", "--out", out]
                now[row], speed[row] = _around(reproduce, cold=cold)
        pytest = [sys.executable, "-m", "pytest", "-q", "-n", "2", "-m", "not slow"]
        tests = [*pytest, "-p", "no:cacheprovider"]
        now[rows[8]], speed[rows[8]] = _around(tests, cwd=root)
        with tempfile.TemporaryDirectory() as out:
            campaign = [*verify, "campaign", "--out", out, "--iid", "2000"]
            now[rows[9]], speed[rows[9]] = _around(campaign, ok=VERDICTS)
    print(
        "what a user waits for (one simulation at the start of this run: "
        f"{simulation * 1e3:.1f} ms):"
    )
    for name, before, target in WAITS:
        value = now[name]
        shown = (
            "not timed (--long; psy-taliro; or it failed, above)"
            if value is None
            else (
                f"{value:8.3f} s = {value / speed[name]:7.1f} simulations"
                f" ({speed[name] * 1e3:.1f} ms each then)"
            )
        )
        print(f"  {name:<56} now {shown}; before {before}; target {target}")


if __name__ == "__main__":
    main()
