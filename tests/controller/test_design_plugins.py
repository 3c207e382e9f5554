"""Designs from installed packages (entry-point group ``blf_harness.designs``): each is checked
against the conditions the derivation needs when it is loaded, and refused, with the condition
named, when it breaks one."""

from __future__ import annotations

import importlib.metadata
import re
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from controller import ScenarioError, paper_static
from controller import designs as registry
from controller.designs import (
    DESIGN_PLUGINS,
    DESIGNS,
    Quadratic,
    TimeVaryingAsymmetricBarrier,
    check_design,
)
from verification.cli import main


class Rational(TimeVaryingAsymmetricBarrier):
    """The paper's limits with the rational barrier ``E = xi^2 / (1 - xi^2)``."""

    name = "rational-test"

    @staticmethod
    def shape(xi: Any) -> Any:
        return xi**2 / (1 - xi**2)

    @staticmethod
    def shape_slope(xi: Any) -> Any:
        return 2 * xi / (1 - xi**2) ** 2

    @staticmethod
    def shape_at(xi: Any, gap: Any) -> Any:
        return xi**2 / (gap * (2 - gap))

    @staticmethod
    def shape_slope_at(xi: Any, gap: Any) -> Any:
        return 2 * xi / (gap * (2 - gap)) ** 2


class WrongSlope(Rational):
    name = "wrong-slope"

    @staticmethod
    def shape_slope(xi: Any) -> Any:
        return xi / (1 - xi**2) ** 2  # half the derivative

    @staticmethod
    def shape_slope_at(xi: Any, gap: Any) -> Any:
        return xi / (gap * (2 - gap)) ** 2


class Shifted(Rational):
    name = "shifted"

    @staticmethod
    def shape(xi: Any) -> Any:
        return xi**2 / (1 - xi**2) + 0.1

    @staticmethod
    def shape_at(xi: Any, gap: Any) -> Any:
        return xi**2 / (gap * (2 - gap)) + 0.1


class Pushing(Rational):
    name = "pushing"

    @staticmethod
    def shape_slope(xi: Any) -> Any:
        return -2 * xi / (1 - xi**2) ** 2

    @staticmethod
    def shape_slope_at(xi: Any, gap: Any) -> Any:
        return -2 * xi / (gap * (2 - gap)) ** 2


class InheritedSlope(TimeVaryingAsymmetricBarrier):
    """The rational shape and slope, but the log barrier's exact-gap slope, inherited."""

    name = "inherited-slope"
    shape = staticmethod(Rational.shape)
    shape_slope = staticmethod(Rational.shape_slope)
    shape_at = staticmethod(Rational.shape_at)


class ExactShapeOff(Rational):
    """An exact-gap shape one part in a million off the shape."""

    name = "exact-shape-off"

    @staticmethod
    def shape_at(xi: Any, gap: Any) -> Any:
        return (1 + 1e-6) * xi**2 / (gap * (2 - gap))


class NoBarrier(Quadratic):
    name = "no-barrier"
    has_barrier = True


class Tangent(TimeVaryingAsymmetricBarrier):
    """``E = tan(pi xi^2 / 2) / pi``, ``E' = xi / cos^2(pi xi^2 / 2)``, both exact: near
    ``xi = 0`` ``E`` is ``xi^2 / 2``, 1e10 times smaller at the centre of the slope check's
    stencil (``xi ~ 1e-16``) than at its points (``xi +- 6e-6``)."""

    name = "tangent"

    @staticmethod
    def shape(xi: Any) -> Any:
        return np.tan(np.pi * xi * xi / 2) / np.pi

    @staticmethod
    def shape_slope(xi: Any) -> Any:
        return xi / np.cos(np.pi * xi * xi / 2) ** 2

    @staticmethod
    def shape_at(xi: Any, gap: Any) -> Any:
        return np.tan(np.pi * xi * xi / 2) / np.pi

    @staticmethod
    def shape_slope_at(xi: Any, gap: Any) -> Any:
        return xi / np.cos(np.pi * xi * xi / 2) ** 2


def test_the_built_in_designs_and_a_rational_barrier_meet_the_conditions() -> None:
    for design in (*DESIGNS.values(), Rational()):
        check_design(design)


def test_the_slope_checks_rounding_is_that_of_the_values_it_differences() -> None:
    """A valid design whose E at the stencil's centre is far smaller than at its points is
    offered; the same design with its slope one part in a thousand off is still refused."""
    check_design(Tangent())

    class TangentOff(Tangent):
        name = "tangent-off"

        @staticmethod
        def shape_slope(xi: Any) -> Any:
            return 1.001 * xi / np.cos(np.pi * xi * xi / 2) ** 2

        @staticmethod
        def shape_slope_at(xi: Any, gap: Any) -> Any:
            return 1.001 * xi / np.cos(np.pi * xi * xi / 2) ** 2

    with pytest.raises(ScenarioError, match=re.escape("E' = dE/dxi")):
        check_design(TangentOff())


@pytest.mark.parametrize(
    ("design", "condition"),
    [
        (WrongSlope(), "E' = dE/dxi"),
        (Shifted(), "E(0) = 0"),
        (Pushing(), "xi E'(xi) >= 0"),
        (NoBarrier(), "a barrier at |xi| = 1"),
        (InheritedSlope(), "shape_slope_at(xi, 1 - |xi|) = E'(xi)"),
        (ExactShapeOff(), "shape_at(xi, 1 - |xi|) = E(xi)"),
    ],
)
def test_a_design_that_breaks_a_condition_is_refused_naming_it(design: Any, condition: str) -> None:
    with pytest.raises(ScenarioError, match="design condition.*" + re.escape(condition)):
        check_design(design)


def test_the_slope_check_sees_a_one_per_mille_error() -> None:
    class Off(Rational):
        name = "off"

        @staticmethod
        def shape_slope(xi: Any) -> Any:
            return 1.001 * Rational.shape_slope(xi)

        @staticmethod
        def shape_slope_at(xi: Any, gap: Any) -> Any:
            return 1.001 * Rational.shape_slope_at(xi, gap)

    with pytest.raises(ScenarioError, match="E' = dE/dxi"):
        check_design(Off())
    assert np.isfinite(Rational().shape_slope(np.array([0.999]))).all()


@pytest.fixture
def installed(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Two plug-ins as installed packages declare them: one that meets the conditions, one
    whose slope is wrong."""
    (tmp_path / "blf_plugin_probe.py").write_text(
        "from controller.designs import Quadratic\n"
        "class Quartic(Quadratic):\n"
        "    name = 'quartic-probe'\n"
        "    summary = 'quartic V1 = sum xi^2 / 2 + xi^4 / 4 on the quadratic design limits'\n"
        "    def shape(self, xi):\n"
        "        return xi**2 / 2 + xi**4 / 4\n"
        "    def shape_slope(self, xi):\n"
        "        return xi + xi**3\n"
        "class Wrong(Quartic):\n"
        "    name = 'wrong-probe'\n"
        "    def shape_slope(self, xi):\n"
        "        return xi + xi**3 / 2\n"
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    found = importlib.metadata.EntryPoints(
        [
            importlib.metadata.EntryPoint(
                "quartic-probe", "blf_plugin_probe:Quartic", DESIGN_PLUGINS
            ),
            importlib.metadata.EntryPoint("wrong-probe", "blf_plugin_probe:Wrong", DESIGN_PLUGINS),
        ]
    )
    real = importlib.metadata.entry_points

    def entry_points(**selection: Any) -> Any:
        return found if selection.get("group") == DESIGN_PLUGINS else real(**selection)

    monkeypatch.setattr(importlib.metadata, "entry_points", entry_points)
    registry._plugins.cache_clear()
    yield
    registry._plugins.cache_clear()
    sys.modules.pop("blf_plugin_probe", None)


def test_an_installed_design_is_offered_and_a_broken_one_refused(
    installed: None, capsys: pytest.CaptureFixture[str]
) -> None:
    assert "quartic-probe" in registry.designs()
    assert "E' = dE/dxi" in registry.refused_designs()["wrong-probe"]
    assert paper_static(design="quartic-probe").design == "quartic-probe"
    with pytest.raises(ScenarioError, match="refused: design condition E' = dE/dxi"):
        paper_static(design="wrong-probe")
    assert main(["designs"]) == 0
    listed = capsys.readouterr().out
    assert "quartic-probe\tquartic V1" in listed and "wrong-probe (refused)" in listed


def test_a_design_without_a_fast_path_is_refused_before_any_search(
    installed: None, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "check"
    assert main(["check", "--design", "wrong-probe", "--out", str(out)]) == 2
    assert "E' = dE/dxi" in capsys.readouterr().err
    # Its shape is a method of the instance, which numba cannot compile: refused, not run.
    assert main(["check", "--design", "quartic-probe", "--out", str(out)]) == 2
    assert "Quartic.shape must be a @staticmethod" in capsys.readouterr().err
    assert not (out / "summary.json").exists()


def test_plug_in_designs_are_listed_by_name_whatever_order_they_are_installed_in(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """The order in which a Python environment finds its distributions differs between
    machines; ``--design``'s help and the ``designs`` listing must not."""
    real = importlib.metadata.entry_points
    listed = []
    for order in (1, -1):
        found = list(real(group=DESIGN_PLUGINS))[::order]
        assert len(found) >= 2, "needs two installed design plug-ins to mean anything"

        def entry_points(found: list[Any] = found, **selection: Any) -> Any:
            group = selection.get("group")
            return (
                importlib.metadata.EntryPoints(found)
                if group == DESIGN_PLUGINS
                else real(**selection)
            )

        monkeypatch.setattr(importlib.metadata, "entry_points", entry_points)
        registry._plugins.cache_clear()
        listed.append(list(registry.designs()))
    registry._plugins.cache_clear()
    assert listed[0] == listed[1]
    plugins = listed[0][len(registry.DESIGNS) :]
    assert plugins == sorted(plugins)
