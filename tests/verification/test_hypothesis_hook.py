"""The one private Hypothesis hook the searches replace still exists and still works.

Hypothesis draws, now and then, constants it found in the source of local modules imported so
far; for one seed the examples would then depend on what else the process imported. There is
no public setting to turn that off (the hook is internal to ``HypothesisProvider``), so
:func:`verification.search.without_local_constants` swaps it for an empty set. When a
Hypothesis release renames or reworks it, these tests fail first and say where to look,
rather than the searches silently drawing other examples for the committed seeds.
"""

from __future__ import annotations

import importlib
import sys
from pathlib import Path

import hypothesis
import pytest

from verification.search import without_local_constants

WHERE = (
    f"Hypothesis {hypothesis.__version__} changed the private hook "
    "hypothesis.internal.conjecture.providers._get_local_constants that "
    "verification.search.without_local_constants replaces; rework it and re-pin "
    "constraints.txt"
)


def test_the_private_hook_is_where_the_searches_expect_it() -> None:
    try:
        from hypothesis.internal.conjecture import providers
        from hypothesis.internal.constants_ast import Constants
    except ImportError as error:
        pytest.fail(f"{WHERE}: {error}")
    assert callable(getattr(providers, "_get_local_constants", None)), WHERE
    assert callable(getattr(getattr(providers, "CONSTANTS_CACHE", None), "cache", None).clear), (
        WHERE
    )
    assert isinstance(providers._get_local_constants(), Constants), WHERE


def test_a_local_modules_constants_are_drawn_but_not_inside_the_searches(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from hypothesis.internal.conjecture import providers

    (tmp_path / "blf_constants_probe.py").write_text("ODD = 987654.3125\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    importlib.import_module("blf_constants_probe")
    try:
        # Without the swap, Hypothesis has found the module's constant ...
        assert 987654.3125 in providers._get_local_constants().floats, WHERE
        with without_local_constants():
            # ... and with it, the searches see none of any local module.
            inside = providers._get_local_constants()
            assert not inside.floats and not inside.integers and not inside.strings, WHERE
        assert 987654.3125 in providers._get_local_constants().floats, WHERE
    finally:
        sys.modules.pop("blf_constants_probe", None)
