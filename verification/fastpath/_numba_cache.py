"""Loading cached compiled functions without numba's compilation registries.

numba's ``Cache.load_overload`` begins with ``target_context.refresh()``, which imports and
installs every registry of implementations the *compiler* needs. Loading a function from the
on-disk cache needs none of it, only numba's runtime (NRT: the kernel allocates arrays), which
``refresh`` initialises first. :func:`install` makes a cache load initialise the runtime alone,
for every cached function the process loads (the method of numba's class is replaced).
Compiling is unaffected: numba's compiler refreshes both contexts at the start of every
compilation (``numba.core.compiler.CompilerBase.__init__``), so a cache miss, or a new
signature, loads the registries then. The replacement is installed only where
``load_overload`` is the function it was written against (its code names ``refresh``,
``_load_overload`` and ``_guard_against_spurious_io_errors`` and nothing else, as numba 0.68's
does); any other numba keeps its own.

A cache miss is said once per process (:func:`tell_compiling`): numba compiles next.

Why, and what it saves: docs/explanation/performance.md.
"""

from __future__ import annotations

import sys
from typing import Any

#: Said once per process, at the first function the cache does not hold: a wait of seconds
#: should say what it is.
COMPILING = (
    "compiling the fast path at its first run here: once, about 20 s on 2 cores for the "
    "built-in designs (numba caches it)"
)
_told: list[str] = []


def tell_compiling(text: str | None = None) -> None:
    """Say on stderr that compiling starts: ``text`` once, or :data:`COMPILING` if nothing yet.

    A plug-in design's fast path names itself (its notice is said once per design); the
    functions its first run then compiles add nothing to it.
    """
    if text is None:
        if _told:
            return
        text = COMPILING
    elif text in _told:
        return
    _told.append(text)
    print(text, file=sys.stderr, flush=True)


def hush_compiling() -> None:
    """Say nothing of compiling in this process: a pool's worker, whose parent says it once
    for the whole command (the time it gives covers both)."""
    if COMPILING not in _told:
        _told.append(COMPILING)


#: The names numba's own ``Cache.load_overload`` uses, and no others: the function this module
#: replaces (numba 0.68).
EXPECTED_NAMES = frozenset({"refresh", "_guard_against_spurious_io_errors", "_load_overload"})


def _load_overload(self: Any, sig: Any, target_context: Any) -> Any:
    """``Cache.load_overload`` with the runtime initialised instead of the context refreshed."""
    from numba.core.runtime.nrt import rtsys

    rtsys.initialize(target_context)
    with self._guard_against_spurious_io_errors():
        loaded = self._load_overload(sig, target_context)
    if loaded is None:  # not cached: numba compiles it next
        tell_compiling()
    return loaded


def install() -> bool:
    """Replace ``numba.core.caching.Cache.load_overload`` by :func:`_load_overload`, once.

    Returns whether the replacement is in place: ``False`` when numba's function is not the one
    it was written against (then numba's own stays).
    """
    from numba.core import caching

    current = caching.Cache.load_overload
    if current is _load_overload:
        return True
    if frozenset(current.__code__.co_names) != EXPECTED_NAMES:
        return False
    setattr(caching.Cache, "load_overload", _load_overload)  # noqa: B010  (a method, for mypy)
    return True
