"""Cached kernels load without numba's compiler registries
(verification/fastpath/_numba_cache.py)."""

from __future__ import annotations

import importlib
from pathlib import Path
from typing import Any

import pytest
from helpers import run_python
from numba.core import caching

from verification.fastpath import _numba_cache

#: Run in a fresh process: a paper-static simulation, and what it imported. With ``RESTORE``
#: numba's own ``load_overload`` is put back before the first dispatch.
PROBE = """
import hashlib, sys
from numba.core import caching
original = caching.Cache.load_overload
from controller import SCENARIOS
from verification.fastpath import _kernel
from verification.simulation._run import simulate
if {restore}:
    caching.Cache.load_overload = original
trace = simulate(SCENARIOS["paper-static"].make(law="paper", horizon=2.0))
digest = hashlib.sha256(b"".join(a.tobytes() for a in (trace.t, trace.q, trace.tau, trace.V2)))
print(digest.hexdigest(), "numba.np.arraymath" in sys.modules, "scipy.linalg" in sys.modules)
{after}
"""

#: Compiled afresh after the cached loads: reductions whose implementations live in the
#: registries the loads skipped.
COMPILE = """
import numba, numpy as np
total = numba.njit(lambda a: np.sum(np.abs(a)) + np.linalg.norm(a))(np.array([3.0, -4.0]))
print(total, "numba.np.arraymath" in sys.modules)
"""


def _probe(restore: bool, after: str = "") -> list[str]:
    code = PROBE.format(restore=restore, after=after)
    result = run_python(code)
    return result.stdout.split()


@pytest.fixture(scope="module")
def warm() -> None:
    """Every function the probe dispatches is in numba's cache before the probes run: a
    compilation in the probe would load the registries itself."""
    _probe(restore=False)


def _cached(after: str = "") -> list[str]:
    """:func:`_probe` until a run loads every kernel from the cache (three at most): while
    another test process fills the same cache, a run may still find an entry missing and
    compile it, which rightly imports the registries. Where cache loads import them, every
    run does."""
    for _ in range(3):
        found = _probe(restore=False, after=after)
        if found[1:3] == ["False", "False"]:
            break
    return found


def test_installed_where_numba_is_the_one_it_was_written_against() -> None:
    """Loading the kernel installs the replacement (before its first dispatch)."""
    importlib.import_module("verification.fastpath._kernel")
    assert caching.Cache.load_overload is _numba_cache._load_overload
    assert _numba_cache.install()


def test_a_cached_run_loads_no_registries_and_is_the_same_run(warm: None) -> None:
    """The run is bit for bit the one numba's own loading gives, and neither the array
    reductions' registry nor scipy.linalg (numba's BLAS check) is imported for it."""
    mine, theirs = _cached(), _probe(restore=True)
    assert mine[0] == theirs[0]
    assert mine[1:] == ["False", "False"], mine
    assert theirs[1:] == ["True", "True"], theirs  # what the replacement saves


def test_compiling_after_a_cached_load_still_loads_the_registries(warm: None) -> None:
    found = _cached(after=COMPILE)
    assert found[1:3] == ["False", "False"], found
    assert found[3:] == ["12.0", "True"], found


def test_left_alone_where_numba_changed(monkeypatch: pytest.MonkeyPatch) -> None:
    def load_overload(self: Any, sig: Any, target_context: Any) -> Any:
        target_context.refresh()
        target_context.something_new()
        return self._load_overload(sig, target_context)

    monkeypatch.setattr(caching.Cache, "load_overload", load_overload)
    assert not _numba_cache.install()
    assert caching.Cache.load_overload is load_overload


def test_compiling_is_said_once_and_a_plugins_notice_stands_for_its_functions(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setattr(_numba_cache, "_told", [])
    _numba_cache.tell_compiling()
    _numba_cache.tell_compiling()
    assert capsys.readouterr().err == _numba_cache.COMPILING + "\n"
    _numba_cache.tell_compiling("compiling the fast path of design 'a'")
    _numba_cache.tell_compiling("compiling the fast path of design 'a'")
    _numba_cache.tell_compiling("compiling the fast path of design 'b'")
    assert capsys.readouterr().err.splitlines() == [
        "compiling the fast path of design 'a'",
        "compiling the fast path of design 'b'",
    ]
    monkeypatch.setattr(_numba_cache, "_told", [])
    _numba_cache.tell_compiling("compiling the fast path of design 'a'")
    _numba_cache.tell_compiling()  # the plug-in's own functions, compiled next
    assert capsys.readouterr().err.splitlines() == ["compiling the fast path of design 'a'"]


@pytest.mark.slow
def test_a_first_run_says_that_it_compiles_and_a_cached_one_is_silent(tmp_path: Path) -> None:
    """With an empty numba cache the built-in kernel compiles (tens of seconds): the process
    says so on stderr, once; a second process finds the cache and says nothing."""
    probe = (
        "from controller import paper_static\n"
        "from verification import simulate\n"
        "simulate(paper_static(horizon=0.2))\n"
    )
    first = run_python(probe, env={"NUMBA_CACHE_DIR": str(tmp_path)}, timeout=900)
    assert first.stderr.count(_numba_cache.COMPILING) == 1, first.stderr
    again = run_python(probe, env={"NUMBA_CACHE_DIR": str(tmp_path)}, timeout=900)
    assert "compiling" not in again.stderr, again.stderr
    # reproduce's pool compiles the maps' integrator meanwhile: the command says it once.
    pooled = (
        "from verification.search import start_pool\n"
        "from verification import simulate\n"
        "from controller import paper_static\n"
        "with start_pool(2) as pool:\n"
        "    simulate(paper_static(horizon=0.2))\n"
    )
    fresh = tmp_path / "fresh"
    both = run_python(pooled, env={"NUMBA_CACHE_DIR": str(fresh)}, timeout=900)
    assert both.stderr.count(_numba_cache.COMPILING) == 1, both.stderr
