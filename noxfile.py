"""CI and development sessions: ``nox -s tests`` runs in CI; the others on demand."""

from __future__ import annotations

import nox

nox.options.sessions = ["tests", "slow", "lint", "typecheck", "docs"]
nox.options.reuse_existing_virtualenvs = True

ONE_CORE = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "NUMBA_NUM_THREADS": "1"}
#: The versions the committed reports were made with: the claims CI re-derives them.
PINNED = ("-c", "constraints.txt")
#: The example design plug-in, an installable package of its own.
EXAMPLE_PLUGIN = "./examples/rational-barrier"
#: The peer falsifier the bench times against the harness (benchmarks/peer.py); its metadata
#: caps Python below 3.13.
PEER = "psy-taliro==3.2.0; python_version < '3.13'"


@nox.session
def tests(session: nox.Session) -> None:
    """The test suite (Hypothesis loads the ``ci`` profile when CI is set), under the versions
    the committed reports were made with, with the example design plug-in installed as a user
    would install theirs (``examples/rational-barrier``): every design test runs on it too."""
    session.install(*PINNED, "-e", ".[test]", EXAMPLE_PLUGIN)
    session.run("pytest", "-n", "2", "-m", "not slow", *session.posargs)


@nox.session
def slow(session: nox.Session) -> None:
    """The tests marked slow: the reference paths against tight Radau and the fast path, the
    derived global error bounds (CI runs them after ``tests``)."""
    session.install(*PINNED, "-e", ".[test]", EXAMPLE_PLUGIN)
    session.run("pytest", "-n", "2", "-m", "slow", *session.posargs)


@nox.session
def properties(session: nox.Session) -> None:
    """The property tests under the ``thorough`` Hypothesis profile (long; not in CI)."""
    session.install("-e", ".[test]")
    session.run(
        "pytest",
        "tests/verification/test_properties.py",
        "tests/verification/test_strategies.py",
        *session.posargs,
        env={"HYPOTHESIS_PROFILE": "thorough"},
    )


@nox.session
def replay(session: nox.Session) -> None:
    """Replay the committed corpus of counterexamples (``tests/corpus``)."""
    session.install("-e", ".[test]")
    session.run(
        "pytest",
        "tests/verification/test_corpus.py",
        *session.posargs,
        env={"HYPOTHESIS_PROFILE": "replay"},
    )


@nox.session
def mutants(session: nox.Session) -> None:
    """The search on every deliberately broken controller: kill rate and the property per kill."""
    session.install("-e", ".")
    session.run("python", "-m", "verification", "mutants", *session.posargs, env=ONE_CORE)


@nox.session
def lint(session: nox.Session) -> None:
    """ruff lint and format check."""
    session.install(*PINNED, "ruff")
    session.run("ruff", "check", ".")
    session.run("ruff", "format", "--check", ".")


@nox.session
def typecheck(session: nox.Session) -> None:
    """mypy --strict on controller/ and verification/."""
    session.install(*PINNED, "-e", ".[dev]")
    session.run("mypy")


@nox.session
def docs(session: nox.Session) -> None:
    """Build the documentation site into site/ in strict mode: a warning or a broken link fails.
    The reference pages are generated from the registries at every build (docs/reference.py)."""
    session.install(*PINNED, "-e", ".[docs]", EXAMPLE_PLUGIN)
    session.run("mkdocs", "build", "--strict", *session.posargs, env={"NO_MKDOCS_2_WARNING": "1"})


@nox.session
def reproduce(session: nox.Session) -> None:
    """Regenerate the paper's figures into reports/ (or the folder given after --)."""
    session.install("-e", ".")
    session.run(
        "python", "-m", "verification", "reproduce", "--out", *(session.posargs or ["reports"])
    )


@nox.session
def bench(session: nox.Session) -> None:
    """Per-simulation medians (fast, reference, baseline), ratios, search throughput (of the
    built-in designs and of the example plug-in), the peer falsifier, and every wait of a user
    (``-- --long`` adds reproduce, the test session and the campaign, which need ``[test]``)."""
    session.install(*PINNED, "-e", ".[test]", EXAMPLE_PLUGIN, PEER)
    session.run("python", "benchmarks/bench.py", *session.posargs, env=ONE_CORE)


@nox.session
def accuracy(session: nox.Session) -> None:
    """Each path against Radau at rtol = 1e-10 on both paper scenarios and both laws."""
    session.install("-e", ".")
    session.run("python", "benchmarks/accuracy.py", *session.posargs, env=ONE_CORE)


@nox.session(name="campaign-bench")
def campaign_bench(session: nox.Session) -> None:
    """i.i.d. scenarios/s per core, search examples/s (8 properties), 2- vs 1-worker speed-up."""
    session.install("-e", ".")
    session.run("python", "benchmarks/campaign_bench.py", *session.posargs, env=ONE_CORE)


@nox.session
def reports(session: nox.Session) -> None:
    """Regenerate everything under reports/: the claims matrix as a campaign (every design,
    both paper scenarios, both laws, 200 examples per search and 2,000 i.i.d. draws, seed 1;
    the paper's design again under 5 and 50 N m torque limits), the certificates of its
    violations, the claims table and registry, the figures, feasible sets and the series under
    torque limits, under the pinned versions (constraints.txt), with the example design plug-in
    installed. The counterexamples' recordings
    are written beside their JSON and stay out of git (``replay FILE.json`` rebuilds one;
    ``python -m verification pictures reports/campaign/cells`` renders them)."""
    # The example plug-in too: the registry proves Lemma 1's premises for its shape.
    session.install(*PINNED, "-e", ".", EXAMPLE_PLUGIN)
    verify = ("python", "-m", "verification")
    # Exit 1 (a violation confirmed) and 5 (some property undecided) are findings, which the
    # claims table reports, not failures of the session.
    # Finished cells are kept (the campaign resumes): `nox -s reports -- --force` redoes them.
    session.run(
        *verify, "campaign", "--out", "reports/campaign", "--iid", "2000", *session.posargs,
        env=ONE_CORE, success_codes=[0, 1, 5],
    )  # fmt: skip
    # The campaign again with actuators limited to 5 and 50 N m: the claims' column groups.
    session.run(
        *verify, "campaign", "--out", "reports/campaign", "--iid", "2000",
        "--designs", "tv-asymmetric-blf", "--torque-limits", "5,50", *session.posargs,
        env=ONE_CORE, success_codes=[0, 1, 5],
    )  # fmt: skip
    # Every confirmed violation that a validated integration can reach, enclosed (60 s each).
    session.run(*verify, "certify", "reports/campaign/cells", env=ONE_CORE)
    session.run(
        *verify, "feasible", "--torque-limits", "--workers", "2", "--out", "reports", env=ONE_CORE
    )
    session.run(*verify, "reproduce", "--out", "reports")  # its README reads the series
    session.run(*verify, "claims", "reports/campaign/cells", "--out", "reports/claims.md")
