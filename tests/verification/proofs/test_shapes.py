"""Lemma 1's premises proved for every design, and refuted for planted and mutant shapes."""

from __future__ import annotations

import numpy as np
import pytest
from flint import arb

from controller import ScenarioError
from controller.designs import DESIGNS, check_design, designs
from verification.proofs import (
    BARRIER_END,
    NOT_PROVED,
    PROVED,
    REFUTED,
    WRONG_BAND,
    Jet,
    WrongBandSlope,
    objects,
    prove_shape,
)

#: The designs the harness offers that are meant to meet Lemma 1: the built-in three and the
#: example plug-in, when it is installed.
MEANT = [*DESIGNS, *(["rational-blf"] if "rational-blf" in designs() else [])]


@pytest.mark.parametrize("name", MEANT)
def test_every_premise_is_proved_for_each_design(name: str) -> None:
    design = designs()[name]
    proofs = prove_shape(design)
    assert [p.status for p in proofs] == [PROVED] * (4 if design.has_barrier else 3), proofs
    assert all(p.seconds < 60 for p in proofs)
    signs = proofs[1]
    bound = 1.0 if design.has_barrier else 3.0
    assert (signs.region[0].low, signs.region[0].high) == (-bound, bound)
    assert signs.region[0].open_high == design.has_barrier and signs.boxes >= 2


@pytest.mark.parametrize("name", MEANT)
def test_the_numeric_check_agrees_with_the_proofs(name: str) -> None:
    """check_design samples the same premises at 2,001 points: it must accept what is proved,
    and the signs must hold at draws of the open interval inside the ends as well."""
    design = designs()[name]
    check_design(design)  # raises on a premise it finds broken
    rng = np.random.default_rng(5)
    edge = 1.0 - BARRIER_END / 2 if design.has_barrier else 3.0
    xi = rng.uniform(-edge, edge, 10_000)
    assert np.all(xi * design.shape_slope(xi) > 0) and np.all(design.shape(xi) > 0)


def test_a_slope_of_the_wrong_sign_in_a_band_is_refuted_inside_the_band() -> None:
    design = WrongBandSlope()
    zero, signs, consistency, barrier = prove_shape(design)
    assert zero.status == PROVED and barrier.status == NOT_PROVED
    assert signs.status == REFUTED and consistency.status == REFUTED
    for proof in (signs, consistency):
        assert proof.counterpoint is not None
        (where,) = proof.counterpoint.where
        assert where.low == where.high and WRONG_BAND[0] < abs(where.low) < WRONG_BAND[1]
    # The counter-point, evaluated here on a plain ball: xi E'(xi) is negative there.
    x = signs.counterpoint.where[0].low  # type: ignore[union-attr]
    value = design.shape_slope(objects([Jet(arb(x))]))[0]
    assert arb(x) * value.value < 0
    with pytest.raises(ScenarioError, match="xi E'"):
        check_design(design)  # the sampled check refuses it too


def test_a_barrier_of_finite_height_is_refuted_and_one_of_finite_work_is_not_proved() -> None:
    """The harness's mutant designs claim a barrier that a run can cross (E bounded at it)."""
    steep = prove_shape(designs()["mutant-steep-polynomial"])[-1]
    assert steep.status == REFUTED and steep.counterpoint is not None
    assert steep.counterpoint.where[0].high == 1.0
    work = prove_shape(designs()["mutant-integrable-barrier"])
    assert work[-1].status == NOT_PROVED and "rational" in work[1].detail
