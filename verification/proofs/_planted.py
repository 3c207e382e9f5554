"""Planted false claims: a plant, a regressor and a design the proofs must refute.

Each breaks exactly one of the claims the proofs decide, and nothing else: a workspace that
holds a singular configuration (Property 1), a regressor with one wrong entry (Property 3),
and a barrier whose ``E'`` has the wrong sign in a band next to the barrier (Lemma 1's
premises ``xi E' >= 0`` and ``E' = dE/dxi``, the cancellation of (19)). :func:`refute_planted`
runs each proof and says whether it came out ``refuted`` at a certified counter-point; the kill
campaign (:func:`verification.search.kill_mutants`) lists them beside the mutants.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from controller import Robot
from controller.designs import TimeVaryingAsymmetricBarrier
from verification.proofs._plant import prove_inertia, prove_property_3
from verification.proofs._result import REFUTED, Proof
from verification.proofs._shapes import prove_shape

#: The paper's arm with its base at the centre of the static box |x_i| <= 0.15 m: with
#: l1 = l2 the arm folds onto its base there, q2 = pi, a singular configuration (det J =
#: l1 l2 sin q2 = 0) inside the workspace, where Property 1 is false (Mx is not defined).
CENTRED_ARM = Robot(base=(0.0, 0.0))
SINGULAR_WORKSPACE = (0.15, 0.15)


@dataclass(frozen=True)
class WrongRegressor(Robot):
    """The arm of (39) whose regressor (5) has one entry, row 2 of column 1, of wrong sign."""

    def regressor(self, phi1: Any, phi2: Any, q: Any, qdot: Any) -> Any:
        psi = super().regressor(phi1, phi2, q, qdot).copy()
        psi[..., 1, 0] = -psi[..., 1, 0]
        return psi


#: The band of ``|xi|`` in which :class:`WrongBandSlope`'s ``E'`` has the wrong sign.
WRONG_BAND = (0.95, 0.97)


class WrongBandSlope(TimeVaryingAsymmetricBarrier):
    """The paper's log barrier whose ``E'`` has the wrong sign for ``|xi|`` in
    :data:`WRONG_BAND`, next to the barrier: ``xi E' < 0`` there, and ``E' != dE/dxi``."""

    name = "planted-wrong-band"

    def shape_slope(self, xi: Any) -> Any:
        inside = (np.abs(xi) > WRONG_BAND[0]) & (np.abs(xi) < WRONG_BAND[1])
        right = super().shape_slope(xi)
        return np.where(inside, -right, right)


@dataclass(frozen=True)
class PlantedClaim:
    """A false claim planted for the proofs: its name, what is wrong, and how it is decided.

    ``prove`` returns the proofs of the claims the defect breaks; the defect is caught when one
    of them is ``refuted`` (which carries a certified counter-point by construction).
    """

    name: str
    defect: str
    prove: Callable[[], tuple[Proof, ...]]


#: The planted false claims, in the order the kill campaign tries them.
PLANTED_CLAIMS = (
    PlantedClaim(
        "singular workspace",
        "Property 1 on |x_i| <= 0.15 m about the arm's base: q2 = pi (det J = 0) is inside",
        lambda: (prove_inertia(CENTRED_ARM, SINGULAR_WORKSPACE),),
    ),
    PlantedClaim(
        "wrong regressor",
        "Property 3 for a regressor (5) whose entry (2, 1) has the wrong sign",
        lambda: (prove_property_3(WrongRegressor()),),
    ),
    PlantedClaim(
        "wrong slope band",
        f"Lemma 1 for a log barrier whose E' has the wrong sign for |xi| in {WRONG_BAND}",
        lambda: prove_shape(WrongBandSlope()),
    ),
)


@dataclass(frozen=True)
class Refutation:
    """What became of one planted claim: refuted at a certified counter-point, or not."""

    claim: PlantedClaim
    proofs: tuple[Proof, ...]
    seconds: float

    @property
    def refuted(self) -> tuple[Proof, ...]:
        """The proofs that came out refuted."""
        return tuple(p for p in self.proofs if p.status == REFUTED)

    @property
    def found(self) -> str:
        """The first refuted claim and its counter-point, or ``NOT REFUTED`` and the statuses."""
        if not self.refuted:
            statuses = ", ".join(p.status for p in self.proofs)
            return f"NOT REFUTED: {statuses}"
        first = self.refuted[0]
        return f"{len(self.refuted)} of {len(self.proofs)} refuted; {first.counterpoint}"


def refute_planted(claim: PlantedClaim) -> Refutation:
    """Run the proofs of ``claim`` and time them."""
    start = time.perf_counter()
    proofs = claim.prove()
    return Refutation(claim, proofs, time.perf_counter() - start)
