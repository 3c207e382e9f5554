"""A peer falsifier on the harness's first search: PSY-TaLiRo calling this project's ``simulate``.

The search is the one :mod:`bench` times first: the barrier (Theorem 1 (i)) on the paper's
static scenario under the printed law. PSY-TaLiRo 3.2 (``staliro``) searches six static inputs
around that scenario, with the ranges of the harness's own scenario space
(:data:`verification.scenarios.DISTRIBUTION`): the initial position as a share of the start box
``|x_i(0)| < kc_i(0)`` per axis (``[-0.9999, 0.9999]``), the initial velocity per axis
(``[-1, 1]`` m/s) and the initial estimates as factors of the true masses (``[-1, 3]``). Its
cost is the harness's barrier margin, :func:`verification.properties.barrier` (``1 - max |xi|``,
negative when the run hit the barrier). Each sample is one in-process ``simulate`` of the
fast path, already compiled and loaded: what is timed is the search to its first raw
falsifying sample (negative cost; unshrunk, unconfirmed), as a falsifier user would see it.

``peer_first_violation`` returns the seconds and the samples to it for each optimizer and seed.
It needs ``psy-taliro`` (installed by ``nox -s bench``); without it, it returns ``None``.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from controller import paper_static
from controller.designs import design_of
from verification import properties, simulate
from verification.scenarios import DISTRIBUTION, span

#: The optimizers compared: PSY-TaLiRo's uniform random search, stopped at the first negative
#: cost, and its dual annealing (scipy's), which stops when the cost goes below 0 too.
OPTIMIZERS = ("uniform random", "dual annealing")

#: Samples each search may spend before it counts as not finding one.
BUDGET = 2000


def peer_first_violation(seeds: int) -> dict[str, list[tuple[float, int]]] | None:
    """Seconds and samples to the first falsifying sample, per optimizer, for ``seeds`` seeds
    (``nan`` seconds where the budget ran out first); ``None`` without PSY-TaLiRo."""
    try:
        import staliro
        from staliro.optimizers import DualAnnealing, UniformRandom
    except ImportError:
        return None
    base = paper_static(law="paper")
    centre, half = design_of(base).start_box(base)
    masses = np.array([base.robot.m1, base.robot.m2])
    simulate(base)  # compiled and loaded before timing, as a falsifier's own model would be
    first: list[tuple[float, int]] = []
    count = [0]

    @staliro.costfunc
    def cost(inputs: Any) -> float:
        s = inputs.static
        scenario = base.replace(
            initial_position=tuple(centre + np.array([s["share_1"], s["share_2"]]) * half),
            initial_velocity=(s["velocity_1"], s["velocity_2"]),
            theta_hat0=tuple(np.array([s["estimate_1"], s["estimate_2"]]) * masses),
        )
        count[0] += 1
        margin = float(properties.barrier(simulate(scenario)).margin)
        if margin < 0 and not first:
            first.append((time.perf_counter(), count[0]))
        return margin

    position = span(DISTRIBUTION["initial_position"]["anywhere"])
    velocity = span(DISTRIBUTION["initial_velocity"])
    estimate = span(DISTRIBUTION["theta_hat0"]["far"])
    found: dict[str, list[tuple[float, int]]] = {}
    for name, optimizer in zip(
        OPTIMIZERS, (UniformRandom(min_cost=0.0), DualAnnealing(0.0)), strict=True
    ):
        found[name] = []
        for seed in range(seeds):
            options = staliro.TestOptions(
                static_inputs={
                    "share_1": position,
                    "share_2": position,
                    "velocity_1": velocity,
                    "velocity_2": velocity,
                    "estimate_1": estimate,
                    "estimate_2": estimate,
                },
                iterations=BUDGET,
                runs=1,
                seed=seed + 1,  # PSY-TaLiRo seeds start at 1
            )
            first.clear()
            count[0] = 0
            start = time.perf_counter()
            staliro.test(cost, optimizer, options)
            at, samples = first[0] if first else (float("nan"), count[0])
            found[name].append((at - start, samples))
    return found
