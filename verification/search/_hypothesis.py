"""The one place the search reaches into Hypothesis's internals.

Hypothesis has no public setting for what :func:`without_local_constants` does, so it swaps a
private hook; ``tests/verification/test_hypothesis_hook.py`` pins that hook and fails, naming
it, when a Hypothesis release moves it.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator


@contextlib.contextmanager
def without_local_constants() -> Iterator[None]:
    """Run searches that draw the same examples for a seed whatever the process imported.

    Hypothesis also draws, now and then, numbers it finds in the source of every local module
    imported so far (``hypothesis.internal.conjecture.providers``): which those are depends on
    what the process happened to import (the Python API and the command line differ, and so
    does a session that imported ``matplotlib.pyplot``), and so, for one seed, would the
    examples. The searches run with that set empty; Hypothesis's own constants stay.

    Hypothesis offers no public setting for this (the hook belongs to its own provider), so
    its private ``_get_local_constants`` is swapped; ``tests/verification/test_hypothesis_hook.py``
    fails, naming the hook, when a release moves it.
    """
    from hypothesis.internal.conjecture import providers
    from hypothesis.internal.constants_ast import Constants

    real = providers._get_local_constants
    empty = Constants()
    providers._get_local_constants = lambda: empty
    providers.CONSTANTS_CACHE.cache.clear()
    try:
        yield
    finally:
        providers._get_local_constants = real
        providers.CONSTANTS_CACHE.cache.clear()
