"""CI and development sessions: ``nox -s tests`` runs in CI; the others on demand."""

from __future__ import annotations

import nox

nox.options.sessions = ["tests", "lint", "typecheck"]
nox.options.reuse_existing_virtualenvs = True

ONE_CORE = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "NUMBA_NUM_THREADS": "1"}


@nox.session
def tests(session: nox.Session) -> None:
    """The test suite (Hypothesis loads the ``ci`` profile when CI is set)."""
    session.install("-e", ".[test]")
    session.run("pytest", "-n", "2", *session.posargs)


@nox.session
def lint(session: nox.Session) -> None:
    """ruff lint and format check."""
    session.install("ruff>=0.6")
    session.run("ruff", "check", ".")
    session.run("ruff", "format", "--check", ".")


@nox.session
def typecheck(session: nox.Session) -> None:
    """mypy --strict on controller/ and verification/."""
    session.install("-e", ".[dev]")
    session.run("mypy")


@nox.session
def reproduce(session: nox.Session) -> None:
    """Regenerate the paper's figures into reports/ (or the folder given after --)."""
    session.install("-e", ".")
    session.run(
        "python", "-m", "verification", "reproduce", "--out", *(session.posargs or ["reports"])
    )


@nox.session
def bench(session: nox.Session) -> None:
    """Median wall time per simulation: fast path, reference path, numpy baseline; ratios."""
    session.install("-e", ".")
    session.run("python", "benchmarks/bench.py", *session.posargs, env=ONE_CORE)


@nox.session
def accuracy(session: nox.Session) -> None:
    """Each path against Radau at rtol = 1e-10 on both paper scenarios and both laws."""
    session.install("-e", ".")
    session.run("python", "benchmarks/accuracy.py", *session.posargs, env=ONE_CORE)
