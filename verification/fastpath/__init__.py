"""The fast path: the closed loop compiled by numba, and the only package that imports numba.

:func:`fast_path` binds a scenario to its compiled kernel (the built-in one, or a plug-in
design's own module written and cached by this package) and its packed arrays; every other
layer calls the fast path through the :class:`FastPath` it returns, and reads its statuses,
coordinates and signal names here. The deliberately broken controllers and harness defects
that the harness's own tests plant live here too, because only the fast path implements them.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from verification._lazy import attach

if TYPE_CHECKING:
    from verification.fastpath._facade import FastPath as FastPath
    from verification.fastpath._facade import fast_path as fast_path
    from verification.fastpath._generated import CACHE_VARIABLE as CACHE_VARIABLE
    from verification.fastpath._generated import cache_dir as cache_dir
    from verification.fastpath._kernel import APPROACH_COLUMNS as APPROACH_COLUMNS
    from verification.fastpath._kernel import BARRIER_REACHED as BARRIER_REACHED
    from verification.fastpath._kernel import BUDGET_EXHAUSTED as BUDGET_EXHAUSTED
    from verification.fastpath._kernel import COMPLETED as COMPLETED
    from verification.fastpath._kernel import DIVERGED as DIVERGED
    from verification.fastpath._kernel import FIELD_ULPS as FIELD_ULPS
    from verification.fastpath._kernel import GAP as GAP
    from verification.fastpath._kernel import JOINT as JOINT
    from verification.fastpath._kernel import LEFT_REGION as LEFT_REGION
    from verification.fastpath._kernel import OK as OK
    from verification.fastpath._kernel import RESOLUTION_REACHED as RESOLUTION_REACHED
    from verification.fastpath._kernel import SIGNALS as SIGNALS
    from verification.fastpath._kernel import STEP_UNDERFLOW as STEP_UNDERFLOW
    from verification.fastpath._mutants import BASE_LAW as BASE_LAW
    from verification.fastpath._mutants import CROSSABLE_DESIGNS as CROSSABLE_DESIGNS
    from verification.fastpath._mutants import DEFECT_CODES as DEFECT_CODES
    from verification.fastpath._mutants import HARNESS_DEFECTS as HARNESS_DEFECTS
    from verification.fastpath._mutants import MUTANTS as MUTANTS
    from verification.fastpath._mutants import HarnessDefect as HarnessDefect
    from verification.fastpath._mutants import IntegrableBarrier as IntegrableBarrier
    from verification.fastpath._mutants import Mutant as Mutant
    from verification.fastpath._mutants import SteepPolynomial as SteepPolynomial
    from verification.fastpath._mutants import mutant_laws as mutant_laws
    from verification.fastpath._numba_cache import hush_compiling as hush_compiling

if not TYPE_CHECKING:  # a type checker reads the imports above, and refuses any other name
    __getattr__, __dir__, __all__ = attach(__name__, __file__)
