"""What several test files share: the committed folders they read and one way to run Python.

pytest puts ``tests/support/`` on the path (``pythonpath`` in pyproject.toml), so a test file
imports this module as ``helpers``.
"""

from __future__ import annotations

import os
import subprocess
import sys
from collections.abc import Mapping
from pathlib import Path

import numpy as np
from numpy.testing import assert_allclose

ROOT = Path(__file__).resolve().parents[2]
#: The committed reports (``python -m verification reproduce`` and the campaign write them).
REPORTS = ROOT / "reports"
#: The committed campaign's cells, one folder (``summary.json``, counterexamples) each.
CELLS = REPORTS / "campaign" / "cells"
#: The committed counterexamples that every test run replays.
CORPUS = ROOT / "tests" / "corpus"


def run_python(
    code: str,
    *args: str,
    env: Mapping[str, str] | None = None,
    check: bool = True,
    timeout: float | None = None,
) -> subprocess.CompletedProcess[str]:
    """Run ``code`` in a fresh interpreter (``python -c code *args``), its output captured.

    ``env`` adds to (or overrides) this process's environment. With ``check``, a non-zero exit
    fails the test showing the process's output, which ``CalledProcessError`` would hide.
    """
    environment = None if env is None else {**os.environ, **env}
    done = subprocess.run(
        [sys.executable, "-c", code, *args],
        capture_output=True,
        text=True,
        env=environment,
        timeout=timeout,
    )
    if check:
        assert done.returncode == 0, (
            f"exit {done.returncode}\n--- stdout\n{done.stdout}\n--- stderr\n{done.stderr}"
        )
    return done


#: The signals of a trace that ``controller/`` computes too
#: (:func:`verification.simulation.with_controller_signals` replaces them).
CONTROLLER_SIGNALS = (
    *("t", "q", "qdot", "x", "xdot", "xd", "z", "xi", "ka", "kb", "kc", "alpha", "v", "g"),
    *("theta_hat", "tau", "V1", "V2", "gap", "room"),
)


def assert_kernel_signals_are_controllers(trace: object) -> None:
    """Every signal of a fast-path ``trace`` run in the joint coordinates is ``controller/``'s
    at the same states, to 1e-9 relative (1e-10 of the signal's size absolute)."""
    from verification.simulation import Trace, with_controller_signals

    assert isinstance(trace, Trace)
    assert np.isnan(trace.u).all(), "a step in the gap coordinates: its signals are not joint"
    theirs = with_controller_signals(trace)
    for name in CONTROLLER_SIGNALS:
        ours, expected = getattr(trace, name), getattr(theirs, name)
        scale = max(np.abs(expected).max(), 1e-12)
        assert_allclose(ours, expected, rtol=1e-9, atol=1e-10 * scale, err_msg=name)
