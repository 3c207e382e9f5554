"""The public API as a type checker sees it: real signatures through the lazy facades, not Any.

The facades import their names only under ``TYPE_CHECKING`` and load them lazily at run time;
this asks mypy what it sees through them, and that a name no facade lists is an error.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from helpers import ROOT

PROBE = """\
import verification
from verification import build_registry, check_trace, run_check, simulate
from verification.fastpath import FastPath, fast_path

reveal_type(simulate)
reveal_type(check_trace)
reveal_type(run_check)
reveal_type(build_registry)
reveal_type(fast_path)
verification.no_such_name
"""


def test_a_type_checker_sees_the_facades_real_types(tmp_path: Path) -> None:
    api = pytest.importorskip("mypy.api")
    probe = tmp_path / "probe.py"
    probe.write_text(PROBE)
    out, _, _ = api.run(
        ["--strict", "--cache-dir", str(tmp_path / "cache"), "--config-file", "", str(probe)]
    )
    revealed = [line for line in out.splitlines() if "Revealed type" in line]
    assert len(revealed) == 5, out
    for line in revealed:
        assert "Any" not in line, line
    assert "def (scenario: controller.scenarios.Scenario" in revealed[0]
    assert "-> verification.simulation._run.Trace" in revealed[0]
    assert "-> dict[str, verification.properties." in revealed[1]
    assert "-> verification.search." in revealed[2]
    assert "-> verification.claims." in revealed[3]
    assert "-> verification.fastpath._facade.FastPath" in revealed[4]
    assert 'probe.py:10: error: Module has no attribute "no_such_name"' in out, out


def test_every_facade_name_resolves_to_the_object_it_names() -> None:
    """The lazy import of each listed name gives the object of the module it is listed from."""
    import importlib

    from verification._lazy import exports

    inits = [ROOT / "verification/__init__.py", *sorted(ROOT.glob("verification/*/__init__.py"))]
    facades = [
        ".".join(path.relative_to(ROOT).parent.parts)
        for path in inits
        if "attach(__name__, __file__)" in path.read_text()
    ]
    checked = 0
    for name in facades:
        package = importlib.import_module(name)
        for exported, (module, attribute) in exports(name, package.__file__).items():
            assert getattr(package, exported) is getattr(
                importlib.import_module(module), attribute
            ), f"{name}.{exported}"
            checked += 1
    assert checked > 100
