"""Accuracy: each path at its default tolerance against Radau at rtol = 1e-10 on ``controller``.

For both paper scenarios and both laws, prints the largest end-effector distance in m between the
tight implicit reference and (a) the fast path, (b) the reference path (DOP853), both at
rtol = 1e-8, and (c) the fast path at rtol = 1e-10; and how much the closed loop itself
amplifies a 1e-9 m change of x(0) over the horizon. Run with ``nox -s accuracy`` (minutes: the
tight reference evaluates the numpy right-hand side ~2e5 times per scenario).
"""

from __future__ import annotations

import time

from controller import paper_dynamic, paper_static
from verification import position_deviation, simulate

SCENARIOS = {"paper-static": paper_static, "paper-dynamic": paper_dynamic}


def main() -> None:
    print(
        f"{'scenario':<14} {'law':<15} {'fast 1e-8':>10} {'DOP853 1e-8':>12} {'fast 1e-10':>11} "
        f"{'amplification':>14} {'Radau time':>11}"
    )
    for name, make in SCENARIOS.items():
        for law in ("paper", "sign-corrected"):
            scenario = make(law=law)
            start = time.perf_counter()
            tight = simulate(scenario, method="Radau", rtol=1e-10, atol=1e-12, max_steps=10**8)
            elapsed = time.perf_counter() - start
            fast = position_deviation(simulate(scenario), tight)
            dop = position_deviation(simulate(scenario, method="DOP853"), tight)
            fine = position_deviation(simulate(scenario, rtol=1e-10, atol=1e-12), tight)
            base = simulate(scenario, rtol=1e-12, atol=1e-14)
            nudged = simulate(
                scenario.replace(initial_position=(1e-9, 0.0)), rtol=1e-12, atol=1e-14
            )
            gain = position_deviation(base, nudged) / 1e-9
            print(
                f"{name:<14} {law:<15} {fast:10.2e} {dop:12.2e} {fine:11.2e} {gain:14.1f} "
                f"{elapsed:10.1f}s",
                flush=True,
            )


if __name__ == "__main__":
    main()
